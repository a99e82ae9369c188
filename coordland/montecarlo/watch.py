"""``mc --live``: watch one chosen run of a campaign while it flies.

The watched run (``--live-run N``, with ``--live-controller C``, default the campaign's first
controller) is flown like every other run, in its own batch child, and that child serves it
over the Foxglove WebSocket protocol (``coordland.live``) at ``--realtime-factor`` times real
time. Its log is byte-identical to the same run flown unwatched (the live view only listens to
the log writer). Every other run flies at full speed beside it.

Checked here, before anything is written: the run and controller exist in the campaign, the
address can be listened on (port 0 becomes a concrete port, so the URL said is the real one),
the paced run fits inside the campaign's ``timeout_s``, and the campaign is local (with
``--scheduler`` the run would fly, and listen, on another machine).
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass

from coordland.errors import InputError
from coordland.live.options import LiveOptions, checked_in_parent
from coordland.montecarlo.spec import CampaignSpec


@dataclass(frozen=True, slots=True)
class LiveWatch:
    """Which run of a campaign is served live, and how."""

    options: LiveOptions
    run: int
    controller: str

    def wants(self, run: int, controller: str) -> LiveOptions | None:
        """The live options for this job if it is the watched one, else None."""
        return self.options if (run, controller) == (self.run, self.controller) else None


def add_watch_arguments(parser: argparse.ArgumentParser) -> None:
    """``--live`` ... ``--realtime-factor`` (coordland.cli) plus ``--live-run``, ``--live-controller``."""
    from coordland.argtypes import int_in
    from coordland.cli import add_live_arguments

    add_live_arguments(parser, "one run of the campaign (--live-run, --live-controller)")
    parser.add_argument(
        "--live-run", type=int_in(0, 10**9, "a run index"), default=0, metavar="N",
        help="with --live: the run served live, its index in the campaign from 0 (default: 0)",
    )  # fmt: skip
    parser.add_argument(
        "--live-controller", default=None, metavar="NAME",
        help="with --live: the controller of the run served live (default: the campaign's "
        "first controller)",
    )  # fmt: skip


def watch_from_args(
    args: argparse.Namespace, spec: CampaignSpec, duration_s: float
) -> LiveWatch | None:
    """The LiveWatch of ``--live`` (None without it), checked against the campaign; says on
    stderr where to connect."""
    from coordland.cli import live_from_args

    options = live_from_args(args)
    if options is None:
        return None
    if args.scheduler is not None:
        raise InputError(
            "--live with --scheduler: the watched run would fly, and listen, on a Dask worker; "
            "watch a run of a local campaign"
        )
    if args.live_run >= spec.runs:
        raise InputError(f"--live-run {args.live_run}: the campaign has runs 0..{spec.runs - 1}")
    controller = args.live_controller or spec.controllers[0]
    if controller not in spec.controllers:
        raise InputError(
            f"--live-controller {controller}: not a controller of the campaign "
            f"({', '.join(spec.controllers)})"
        )
    paced_s = duration_s / options.realtime_factor
    if paced_s >= spec.timeout_s:
        raise InputError(
            f"--realtime-factor {options.realtime_factor:g}: the watched run would take about "
            f"{paced_s:.0f} s, beyond the campaign's timeout_s {spec.timeout_s:g} (raise "
            "--realtime-factor or timeout_s)"
        )
    options = checked_in_parent(options)
    sys.stderr.write(
        f"live view: run {args.live_run} ({controller}) at {options.url} while it flies "
        f"(Foxglove: Open connection -> Foxglove WebSocket -> {options.url}), paced at "
        f"{options.realtime_factor:g}x real time\n"
    )
    sys.stderr.flush()
    return LiveWatch(options, args.live_run, controller)
