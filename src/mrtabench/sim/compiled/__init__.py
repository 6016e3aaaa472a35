"""The robot shell's event loop in compiled code, and the teams it runs whole.

An exact re-implementation of :class:`~mrtabench.sim.shell.Simulation` for the trials it
accepts (:func:`supports`), over arrays with Numba; the Python shell and the Python
allocator classes stay the reference (``tests/integration/test_compiled_core.py``,
``tests/integration/test_compiled_consensus.py``). docs/architecture.md, "The compiled
layer", gives the modules and what each may import:

* :mod:`.layout`: the array layouts; :mod:`.heap`: the heaps and random draws;
  :mod:`.clock`: the allocator clock; :mod:`.bus`: publication through the loss models;
  :mod:`.view`: what a robot's view is made of; :mod:`.loop`: the events and robot rules;
* :mod:`.teams`: one module per allocator team, and :mod:`.registry`, the loop's door to them;
* :mod:`.driver`: :class:`CompiledShell`, which imports a started simulation's state,
  drives the loop and writes the records back; :mod:`.warm`: building the teams once.
"""

from .driver import CompiledShell, run_quiet, supports
from .warm import ready

__all__ = ["CompiledShell", "ready", "run_quiet", "supports"]
