"""Running many independent shards of a study (images, painting states) in this process or on
the workers of a Dask cluster, resumably: see ``run.py``. Knows nothing of painting."""
