import os

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")  # before torch: see causeway_train.__main__

import pytest
import torch

from tiny_dataset import write_tiny_dataset

torch.set_num_threads(2)


@pytest.fixture(scope="session")
def tiny_dataset(tmp_path_factory):
    """Nine 6-frame clips of 64x36 pixels: train 6, val 2, test 1."""
    return write_tiny_dataset(tmp_path_factory.mktemp("tiny-dataset"))
