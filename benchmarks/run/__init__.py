"""Running cases × distributors into one run folder: preparation, worker processes, skips, per-point files,
resume, fingerprints and the manifest.
"""
