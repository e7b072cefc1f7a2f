"""Infotaxis (Vergassola 2007; thesis 2.3.1, 4.3, 4.4): grid posterior, model, moves.

See docs/infotaxis.md. The kernels take flat arrays (the model as
:func:`model_vector`, buffers as :class:`InfotaxisBuffers`) so the episode
kernel can run Infotaxis() nodes without allocating.
"""

from common.infotaxis._idb import expected_detection_map, idb_rmse, mean_wind
from common.infotaxis._map import (
    MOVES,
    T_G,
    T_HIT,
    T_MISS,
    bayes_update,
    build_tables,
    choose_move,
    expected_entropy_terms,
)
from common.infotaxis._model import (
    N_PARAMS,
    P_DT_OBS,
    P_EVERY,
    PlumeModel,
    correlation_length,
    detection_rate,
    model_vector,
    not_found_factor,
)
from common.infotaxis._robot import (
    InfotaxisBuffers,
    empty_buffers,
    grid_shape_cells,
    infotaxis_goal,
    infotaxis_observe,
    make_buffers,
    robot_cell,
)
from common.infotaxis._synthetic import SyntheticResult, synthetic_searches

__all__ = [
    "MOVES",
    "N_PARAMS",
    "P_DT_OBS",
    "P_EVERY",
    "T_G",
    "T_HIT",
    "T_MISS",
    "InfotaxisBuffers",
    "PlumeModel",
    "SyntheticResult",
    "bayes_update",
    "build_tables",
    "choose_move",
    "correlation_length",
    "detection_rate",
    "empty_buffers",
    "expected_detection_map",
    "expected_entropy_terms",
    "grid_shape_cells",
    "idb_rmse",
    "infotaxis_goal",
    "infotaxis_observe",
    "make_buffers",
    "mean_wind",
    "model_vector",
    "not_found_factor",
    "robot_cell",
    "synthetic_searches",
]
