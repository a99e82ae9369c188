"""How much each stage of a reproduction costs: the ``smoke``, ``default`` and ``paper`` budgets.

The paper's own budget is Table 3: N_pop = 70, I_max = 1000 generations for each tuned
controller (paper section 3.4). It does not say how many teacher flights, training epochs or
Monte Carlo runs it used; the ``paper`` figures for those are this project's choice.
``default`` is sized to finish within an hour on this 2-core machine while other engineers'
jobs share it, ``smoke`` within 15 minutes (``default`` was 6 x 3 with 5 perturbed runs until a
run of it measured 7 min 21 s on the current loop: it was enlarged to use the hour better); the wall times measured are in
docs/reproduction.md. The robustness screen (``screen_runs`` flights of each candidate member,
at most ``screen_candidates`` members) is this project's addition (tuning_stage.py).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

from coordland.errors import InputError


@dataclass(frozen=True, slots=True)
class Budget:
    """The sizes of one reproduction (every stage)."""

    name: str
    tune_pop: int  # NSGA-II population (Table 3 N_pop)
    tune_generations: int  # NSGA-II generations, the initial one included (Table 3 I_max)
    teacher_flights: int  # tuned-teacher flights: one calm, the rest light turbulence (training)
    ood_flights: (
        int  # teacher flights in moderate turbulence, never trained on (out of distribution)
    )
    train_epochs: int  # Levenberg-Marquardt epochs at most
    train_hidden: int  # rough neurons in the hidden layer (the paper does not give it)
    calm_runs: int  # campaign runs in calm air (identical without dispersions)
    perturbed_runs: int  # campaign runs per perturbed condition (turbulence, fault)
    screen_runs: int  # runs of the robustness screen of a candidate member (tuning_stage.py)
    screen_candidates: int  # front members screened at most, lowest J1 + J2 first

    def __post_init__(self) -> None:
        for name in ("tune_pop", "tune_generations", "teacher_flights", "ood_flights", "train_epochs",
                     "train_hidden", "calm_runs", "perturbed_runs", "screen_runs",
                     "screen_candidates"):  # fmt: skip
            if getattr(self, name) < 1:
                raise InputError(f"budget {self.name}: {name} must be >= 1")
        if self.tune_pop < 4:
            raise InputError(f"budget {self.name}: tune_pop must be >= 4 (NSGA-II mating)")

    @property
    def tune_evaluations(self) -> int:
        """Evaluations of one tuning run, if no offspring is a duplicate."""
        return self.tune_pop * self.tune_generations

    def to_dict(self) -> dict[str, object]:
        return asdict(self)


PAPER_POP = 70  # Table 3 N_pop
PAPER_GENERATIONS = 1000  # Table 3 I_max

_B = Budget
BUDGETS: dict[str, Budget] = {
    #            name    pop  gens  teacher ood epochs hidden calm pert screen cand
    "smoke": _B("smoke", 4, 2, 2, 1, 40, 10, 1, 1, 1, 1),
    "default": _B("default", 12, 5, 5, 2, 200, 12, 1, 10, 3, 3),
    "paper": _B("paper", PAPER_POP, PAPER_GENERATIONS, 20, 5, 300, 12, 1, 100, 10, 10),
}  # fmt: skip


def budget(name: str) -> Budget:
    """The budget called ``name`` (InputError listing the valid ones)."""
    if name not in BUDGETS:
        raise InputError(f"unknown budget {name!r}; valid: {', '.join(BUDGETS)}")
    return BUDGETS[name]
