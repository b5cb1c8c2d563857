"""Learning symbolic models from option data (Konidaris, Kaelbling & Lozano-Pérez 2018).

The learner sees a domain only through :class:`kinesym.options.OptionDomain`; it names none.

>>> from kinesym.domains import make_domain
>>> from kinesym.symbols import collect, learn_model
>>> data = collect(make_domain("playroom"), 2000, seed=0)
>>> model = learn_model(data, seed=0)
>>> model.abstract_state(data.s[0])          # doctest: +SKIP
"""

from kinesym.symbols.build import compute_factors, learn_model
from kinesym.symbols.data import OptionDataset, collect
from kinesym.symbols.density import Density, fit_density
from kinesym.symbols.learn import InitiationClassifier
from kinesym.symbols.model import Symbol, SymbolicModel
from kinesym.symbols.partition import Partition, partition_options

__all__ = ["Density", "InitiationClassifier", "OptionDataset", "Partition", "Symbol", "SymbolicModel",
           "collect", "compute_factors", "fit_density", "learn_model", "partition_options"]
