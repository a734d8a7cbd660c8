"""The compiled kernels (numba), imported only when a function first needs them
(``armkit._dispatch.kernels``). How they are compiled and cached: :mod:`.compile`."""
