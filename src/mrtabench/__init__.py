"""mrtabench: decentralized multi-robot task allocation benchmark (Collaborative Visit).

Data flows one way: scenario -> engine (shell + allocators + bus) -> recorder ->
trial record -> store -> analysis -> report.
"""

__version__ = "0.1.0"
