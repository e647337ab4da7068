"""Datasets: generation into HDF5 shards, and loading."""
