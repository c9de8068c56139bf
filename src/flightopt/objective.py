"""The objectives, in one place: total cost and the penalties of invalid plans.

* total cost [kg] = fuel [kg] + CI [kg/min] x flight time [min] (METHOD.md
  section 6): :func:`total_cost`, the same function in the compiled
  simulator, the routing-grid DP's pruning and the tables;
* the GA's penalty for an invalid plan: a cost no valid plan reaches,
  :func:`ga_penalty`;
* the RTA optimiser's penalty: fuel and flight time well outside every
  window, :func:`rta_penalty`.
"""

from __future__ import annotations

from numba.extending import register_jitable

GA_PENALTY_FUEL_FACTOR = 2.0     # x fuel on board
GA_PENALTY_TIME_H = 48.0         # h, at the cost index
RTA_PENALTY_TIME_FACTOR = 3.0    # x ft_RTA0
RTA_PENALTY_FUEL_FACTOR = 1.5    # x fuel on board


@register_jitable
def total_cost(fuel_kg, time_s, ci):
    """fuel [kg] + ci [kg/min] x time [s] / 60 (numpy arrays or scalars; compiled too)."""
    return fuel_kg + ci * time_s / 60.0


def ga_penalty(fuel_on_board_kg: float, ci: float, fuel_factor: float = GA_PENALTY_FUEL_FACTOR,
               time_h: float = GA_PENALTY_TIME_H) -> float:
    """The total cost [kg] given to an invalid plan: ``fuel_factor`` x the fuel
    on board + |ci| x ``time_h`` hours (a negative CI maximises flight time:
    the penalty stays a large cost)."""
    return fuel_factor * fuel_on_board_kg + abs(ci) * time_h * 60.0


def rta_penalty(fuel_on_board_kg: float, ft0_s: float, fuel_factor: float = RTA_PENALTY_FUEL_FACTOR,
                time_factor: float = RTA_PENALTY_TIME_FACTOR) -> tuple[float, float]:
    """(fuel [kg], flight time [s]) given to an invalid plan in the RTA optimiser."""
    return fuel_factor * fuel_on_board_kg, time_factor * ft0_s
