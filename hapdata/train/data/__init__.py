"""What a run learns from: the grid store and the batches it feeds the network.

- :mod:`~hapdata.train.data.store`: a fixed-record, memory-mapped uint8 store of the input
  and label grids, built once per set of episode files (``DATASET_DIR/.cache/train``);
- :mod:`~hapdata.train.data.dataset`: the parts of a split, and a torch dataset over the
  store that encodes each batch on the fly;
- :mod:`~hapdata.train.data.sampling`: the order of an epoch's batches, on one process or
  split over data-parallel ranks;
- :mod:`~hapdata.train.data.augment`: the symmetries of the square window applied at
  training time.
"""
