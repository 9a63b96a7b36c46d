"""What a run's answers mean: the summary's metrics, continuity along paths, workspaces, the μ averages at
kinematic singularities, and the claims measured again on variants.
"""
