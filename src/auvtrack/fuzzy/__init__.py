"""Fuzzy inference: membership functions, rule tables as data, Mamdani inference, lookup tables.

Typical use::

    from auvtrack import fuzzy
    dkp, dki, dkd = fuzzy.table1()          # the paper's Table 1 systems
    dkp.evaluate(0.5, -1.0)                 # exact Mamdani centroid (compiled)
    dkp.firing(0.5, -1.0)                   # which rules fired, how strongly
    bank = fuzzy.compile_bank([dkp, dki, dkd], table_size=121)   # what the closed-loop kernel runs
    fuzzy.table_error(dkp, 121)             # measured lookup-table error
"""

from auvtrack.fuzzy.bank import DEFAULT_TABLE_SIZE, compile_bank, table_error
from auvtrack.fuzzy.compiled import MAX_TERMS, FuzzyBank, empty_bank, fuzzy_eval
from auvtrack.fuzzy.membership import (
    Gaussian,
    LeftShoulder,
    MembershipFunction,
    RightShoulder,
    Trapezoid,
    Triangle,
    mf_from_dict,
)
from auvtrack.fuzzy.system import DEFAULT_MIN_FIRING, DEFAULT_RESOLUTION, FuzzySystem
from auvtrack.fuzzy.table1 import FLC_TABLE, TABLE1_DKD, TABLE1_DKI, TABLE1_DKP, standard_flc, table1
from auvtrack.fuzzy.variable import SEVEN_TERM_NAMES, LinguisticVariable, seven_terms

__all__ = [
    "DEFAULT_MIN_FIRING",
    "DEFAULT_RESOLUTION",
    "DEFAULT_TABLE_SIZE",
    "FLC_TABLE",
    "MAX_TERMS",
    "SEVEN_TERM_NAMES",
    "TABLE1_DKD",
    "TABLE1_DKI",
    "TABLE1_DKP",
    "FuzzyBank",
    "FuzzySystem",
    "Gaussian",
    "LeftShoulder",
    "LinguisticVariable",
    "MembershipFunction",
    "RightShoulder",
    "Trapezoid",
    "Triangle",
    "compile_bank",
    "empty_bank",
    "fuzzy_eval",
    "mf_from_dict",
    "seven_terms",
    "standard_flc",
    "table1",
    "table_error",
]
