"""Robot models as constant arrays: DH tables, joint limits, collision bodies, data files."""
