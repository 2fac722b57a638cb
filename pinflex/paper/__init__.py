"""The paper this project began by reproducing ("Separation of motion techniques for
trajectory optimization in flexible redundant robot manipulators", Journal of
Vibroengineering, 2017; docs/model.md): its cases, bounds and reproduction, and only here."""
