"""DGA's Numba kernels, one module per stage of the genetic algorithm (Patel et al. 2020).

They compute exactly what the reference operators of :mod:`..ops` compute, on arrays
(the layout is described in :mod:`..fast`, the facade the rest of the package imports).
Each module imports the kernels it calls from the module that defines them; the order is

* :mod:`.draws` and :mod:`.keys`: a uniform draw as an index; fitness keys;
* :mod:`.repair` (full and bounded), on the keys;
* :mod:`.seeding`, :mod:`.ranking`, :mod:`.operators` and :mod:`.encoding`;
* :mod:`.evolution`, :mod:`.preparation` and :mod:`.challenge`, the calls the search makes.

Every kernel is compiled with :func:`mrtabench.jit.kernel`: this package is part of the
compiled layer, whose disk cache has one stamp, so an edit to any of these files
recompiles all of them.
"""
