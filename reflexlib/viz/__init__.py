"""Pictures of a run: figures and tables, snapshot strips and videos (headless GL), the
interactive viewer."""
