"""Datasets: generation into HDF5 shards, and loading.

>>> ds = exobench.datasets.load("datasets/cartpole-swingup-hard-video-expert")
>>> ds.qlearning_dataset()["observations"].shape
>>> batch = ds.sampler(batch_size=256).sample()   # frame-stacked (x_t, a_t, x_{t+k}, k)
"""

from exobench.datasets.loader import Dataset, Sampler, load, torch_dataset

__all__ = ["Dataset", "Sampler", "load", "torch_dataset"]
