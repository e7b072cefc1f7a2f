"""Genetic programming engine: genomes, primitive sets, SGP and GSynGP operators.

Everything here is pure: operators take an explicit ``numpy.random.Generator``
and the ask/tell :class:`GPEngine` keeps all of its randomness in the
serialisable :class:`GPState`. See docs/gp.md for the design and the
chapter-3 reproduction.
"""

from common.gp._config import Algorithm, GPConfig
from common.gp._engine import GPEngine
from common.gp._genome import (
    Genome,
    GenomeError,
    Node,
    depth,
    genome_from_json,
    genome_from_nodes,
    genome_nodes,
    genome_to_json,
    params_matrix,
    validate,
)
from common.gp._gsyngp import (
    GSynGPResult,
    GSynGPVariant,
    gsyngp_crossover,
    gsyngp_distance,
    gsyngp_steps,
    lcs_masks,
)
from common.gp._gsyngp_kernel import merge_rows
from common.gp._init import ramped_half_and_half, random_tree
from common.gp._kernels import subtree_ends
from common.gp._mutation import MutationVariant, mutate_parameter, node_mutation
from common.gp._primitives import ParamKind, ParamSpec, PrimitiveSet, Symbol
from common.gp._render import render
from common.gp._sets import ant_primitives, osl_primitives, regression_primitives
from common.gp._sgp import subtree_crossover
from common.gp._simplify import simplify
from common.gp._state import (
    GPState,
    state_from_bytes,
    state_from_json,
    state_to_bytes,
    state_to_json,
)

__all__ = [
    "Algorithm",
    "GPConfig",
    "GPEngine",
    "GPState",
    "GSynGPResult",
    "GSynGPVariant",
    "Genome",
    "GenomeError",
    "MutationVariant",
    "Node",
    "ParamKind",
    "ParamSpec",
    "PrimitiveSet",
    "Symbol",
    "ant_primitives",
    "depth",
    "genome_from_json",
    "genome_from_nodes",
    "genome_nodes",
    "genome_to_json",
    "gsyngp_crossover",
    "gsyngp_distance",
    "gsyngp_steps",
    "lcs_masks",
    "merge_rows",
    "mutate_parameter",
    "node_mutation",
    "osl_primitives",
    "params_matrix",
    "ramped_half_and_half",
    "random_tree",
    "regression_primitives",
    "render",
    "simplify",
    "state_from_bytes",
    "state_from_json",
    "state_to_bytes",
    "state_to_json",
    "subtree_crossover",
    "subtree_ends",
    "validate",
]
