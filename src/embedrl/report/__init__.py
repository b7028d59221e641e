"""Pictures and tables of what embedrl produced."""
