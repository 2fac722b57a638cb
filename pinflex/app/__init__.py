"""The user-facing applications: the command line, problem files and weight sweeps."""
