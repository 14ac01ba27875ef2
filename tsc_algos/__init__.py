"""tsc_algos: the paper's algorithms (NES for fixed-time plans, offline MADDPG) on torch/TorchRL."""
