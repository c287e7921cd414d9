"""``fapstream targets``: print a model's per-phone articulatory targets."""
from __future__ import annotations

import argparse
import json

NAME = "targets"
HELP = "print the articulatory target table of a model (--json: {phone: {param: value}})"
ORDER = 11
DESCRIPTION = """\
Print the per-phone targets a coarticulation model uses, one row per phone and
one column per articulatory parameter (normalised units, 0 = neutral face).
For the shipped models this is the knowledge-set table of
fapstream/coart/targets.py (both models share it); for a trained model.json,
the trained values (CM: T; targets: each phone's context-free mean, the trees
refine it per context). --json prints {phone: {param: value}} for tools.

examples:
  fapstream targets                         Czech, shipped targets table
  fapstream targets --lang en --json | jq .UW
  fapstream targets --model cm_trained.json --json > trained.json

exit codes: 0 ok, 1 bad model file, 2 usage."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--model", default="targets", metavar="targets|cm|PATH",
                        help="model (default targets)")
    parser.add_argument("--lang", default=None, choices=("cs", "en"),
                        help="language (default cs; a model file has its own)")
    parser.add_argument("--json", action="store_true", help="print {phone: {param: value}}")


def run(args: argparse.Namespace) -> int:
    from ..artic import ARTIC_PARAMS
    from ..coart.model import KINDS, load_model

    lang = args.lang or "cs"
    m = load_model(args.model, lang)
    if args.lang and m.lang != args.lang and args.model not in KINDS:
        raise ValueError(f"{args.model} is a {m.lang} model, not {args.lang}")
    table = {ph: {p: round(float(m.T[i, j]), 6) for j, p in enumerate(ARTIC_PARAMS)}
             for i, ph in enumerate(m.phones)}
    if args.json:
        print(json.dumps(table, ensure_ascii=False, indent=1))
        return 0
    short = [p.replace("tongue_", "t_").replace("lower_lip_", "ll_") for p in ARTIC_PARAMS]
    print(f"# {m.kind} model, lang {m.lang} ({m.source or 'shipped default'})")
    print("phone " + " ".join(f"{s:>9.9}" for s in short))
    for ph, row in table.items():
        print(f"{ph:<5} " + " ".join(f"{row[p]:>9.3f}" for p in ARTIC_PARAMS))
    return 0
