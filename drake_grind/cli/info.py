"""``drake-grind show`` and ``drake-grind list``: the scenarios."""

from __future__ import annotations

from drake_grind.cli.common import EXIT_COMPLETED


def cmd_show(args) -> int:
    from drake_grind.scenarios import load_scenario, scenario_to_yaml

    print(scenario_to_yaml(load_scenario(args.scenario, args.set)), end="")
    return EXIT_COMPLETED


def cmd_list(args) -> int:
    from drake_grind.scenarios import load_scenario, scenario_kind, shipped_scenarios

    for name in shipped_scenarios():
        sc = load_scenario(name)
        print(f"{name:20s} {scenario_kind(sc):5s} {sc.description}")
    return EXIT_COMPLETED
