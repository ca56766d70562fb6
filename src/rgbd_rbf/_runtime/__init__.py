"""Machinery every stage shares, private to the package: kernels, the cache folder, workers.

Nothing here is public API. It sits below every stage on purpose, and is the one private
subpackage other subpackages may import from (the layer rule of ``docs/ARCHITECTURE.md``):

- `kernels`: the ``@kernel`` decorator of every numba kernel, the compiled module's key,
  loading and argument checks; `build` compiles them ahead of time (``rgbd-rbf compile``),
  `autocompile` does it once in the background after a command that ran them just in time.
- `cachedir`: the one cache folder (features, compiled kernels).
- `workers`: where work runs (joblib processes, a Dask client).
- `aliases`: the import paths of earlier releases, kept for one release.
"""
