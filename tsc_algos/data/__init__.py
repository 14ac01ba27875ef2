"""Offline data (the second stage's only input): the dataset format, collection, transforms."""

from tsc_algos.data.collect import PlanSource, PolicySource, collect, record_episode
from tsc_algos.data.dataset import DatasetError, DatasetSpec, OfflineDataset

__all__ = ["DatasetError", "DatasetSpec", "OfflineDataset", "PlanSource", "PolicySource",
           "collect", "record_episode"]
