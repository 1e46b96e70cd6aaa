"""Fleet scale: many logs on a Dask cluster to Parquet (:mod:`hexfeat.fleet.dask`, the
``dask`` extra; imported on use: ``from hexfeat.fleet import dask as hfd``)."""
