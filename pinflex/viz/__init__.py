"""What a person looks at: plots (matplotlib) and replays (meshcat, HTML)."""
