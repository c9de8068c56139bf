"""Where a route's vertical template puts its special places (initial
cruise, change nodes, end of cruise) and its lowest cruise level: the one
placement rule for batch flights, recorded tracks and the TOML-free
commands (docs/batch.md)."""

from __future__ import annotations


def template_nodes(n_seg: int, step_nm: float, initial_nm: float = 400.0, every_nm: float = 250.0,
                   eoc_before_nm: float = 400.0) -> dict:
    """The vertical template's nodes for a route of ``n_seg`` segments of
    ``step_nm`` [NM] (the one placement rule: batch flights, recorded tracks
    and the TOML-free commands): initial cruise to the node nearest
    ``initial_nm``, a change node every ``every_nm``, the end of cruise
    ``eoc_before_nm`` before the end; on short routes the initial-cruise node
    and the EOC each move to at most a third of the route, so there are fewer
    change points or none. On the thesis' 50 NM grids: node 8, every 5
    segments, EOC 8 segments before the end."""
    init = int(min(max(round(initial_nm / step_nm), 1), max(n_seg // 3, 1)))
    eoc = int(min(max(n_seg - round(eoc_before_nm / step_nm), init + 1, n_seg - max(n_seg // 3, 1)), n_seg - 1))
    eoc = max(eoc, init + 1)
    every = max(int(round(every_nm / step_nm)), 1)
    return {"initial_cruise_node": init, "change_nodes": tuple(range(init, eoc, every)), "eoc_node": eoc}


CLIMB_FT_PER_NM = 150.0   # short routes: the climb a jet makes per NM flown (about 1,000-2,000 ft/min at 400 kt)


def route_template(vertical, n_seg: int, step_nm: float, **places) -> dict:
    """The vertical template's updates for a route of ``n_seg`` segments of
    ``step_nm`` [NM]: the nodes of :func:`template_nodes`, and a cruise level
    range whose lowest level the climb can reach before the initial-cruise
    node: min(the template's lowest, 10,000 ft + CLIMB_FT_PER_NM x the
    distance to that node, to 1,000 ft below, at least 11,000 ft). So short
    routes get lower levels (EGLL -> LFPG, 188 NM: from FL190); long ones
    keep the template's range."""
    nodes = template_nodes(n_seg, step_nm, **places)
    lo, hi = vertical.cruise_alt_ft
    reach = 10000.0 + CLIMB_FT_PER_NM * nodes["initial_cruise_node"] * step_nm
    lo = max(min(lo, float(int(reach // 1000.0) * 1000)), 11000.0)
    return dict(nodes, cruise_alt_ft=(min(lo, hi), hi))
