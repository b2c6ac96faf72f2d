"""`spatial-teach nlu train|info|eval`: build, inspect and measure the language pipeline.

`train` writes a fresh directory (build/nlu-model) and says whether it is the shipped model bit
for bit; only `--replace` (or `--output` naming nlu/model) rebuilds the shipped one.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

BUILD_DIR = Path("build") / "nlu-model"
"""Where `nlu train` writes unless told otherwise, relative to the current directory."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="nlu_command", required=True, metavar="ACTION")
    t = sub.add_parser("train", help="train the role NER from templates/ (about a minute)")
    where = t.add_mutually_exclusive_group()
    where.add_argument("--output", type=Path, default=None,
                       help=f"model directory, new, empty or a model this command wrote (default: {BUILD_DIR})")
    where.add_argument("--replace", action="store_true", help="rebuild the shipped model nlu/model/ in place")
    t.add_argument("--templates", type=Path, default=None, help="templates directory (default: templates/)")
    t.add_argument("--seed", type=int, default=0)
    t.add_argument("--n-train", type=int, default=4000, help="synthesised training sentences")
    t.add_argument("--n-dev", type=int, default=400, help="synthesised dev sentences")
    t.add_argument("--max-steps", type=int, default=None, help="cap on training steps (default: config.cfg)")
    i = sub.add_parser("info", help="what the model was trained from, and whether it is stale")
    i.add_argument("--model", type=Path, default=None)
    e = sub.add_parser("eval", aliases=["evaluate"],
                       help="exact-match accuracy per relation on a labelled JSON Lines file")
    e.add_argument("--data", type=Path, default=None, help="default: tests/data/nlu_heldout.jsonl of this checkout")
    e.add_argument("--model", type=Path, default=None)
    e.add_argument("--errors", action="store_true", help="also list every wrong line")


def run(args: argparse.Namespace) -> int:
    from nlu.train import DEFAULT_MODEL_DIR, TrainingSettings, is_stale, read_record, rebuild_command, train_model

    if args.nlu_command == "train":
        settings = TrainingSettings(seed=args.seed, n_train=args.n_train, n_dev=args.n_dev, max_steps=args.max_steps)
        output = DEFAULT_MODEL_DIR if args.replace else (args.output or BUILD_DIR).resolve()
        trained = train_model(output, args.templates, settings)
        print(f"model written to {output}")
        print(json.dumps({k: trained[k] for k in ("templates_sha256", "seed", "n_train", "dev_scores")}, indent=2))
        print(_against_shipped(output, trained, read_record(DEFAULT_MODEL_DIR)))
        return 0
    if args.nlu_command == "info":
        model = args.model or DEFAULT_MODEL_DIR
        record = read_record(model)
        if record is None:
            print(f"no trained model at {model}; run `{rebuild_command(model)}`")
            return 1
        print(json.dumps(record, indent=2, sort_keys=True))
        stale = is_stale(model)
        print(f"stale: templates or config changed since training; run `{rebuild_command(model)}`" if stale
              else "up to date with templates/")
        return 1 if stale else 0
    if args.nlu_command in ("eval", "evaluate"):
        from nlu.heldout import evaluate, format_report, read_labelled
        from nlu.understander import SpacyUnderstander

        from agent.core.paths import ROOT

        understander = SpacyUnderstander(model_path=args.model)
        understander.setup()
        report = evaluate(understander, read_labelled(args.data or ROOT / "tests" / "data" / "nlu_heldout.jsonl"))
        print(format_report(report, show_errors=args.errors))
        return 0
    return 2


def _against_shipped(output: Path, record: dict[str, Any], shipped: dict[str, Any] | None) -> str:
    """How the new model compares with the shipped one, and how to use or ship it."""
    from nlu.fingerprint import differing_files, environment_differences, input_differences
    from nlu.train import DEFAULT_MODEL_DIR

    if output.resolve() == DEFAULT_MODEL_DIR.resolve():
        return "this is now the shipped model (nlu/model/); `git diff --stat nlu/model` shows whether it changed"
    if shipped is None:
        verdict = "there is no shipped model (nlu/model/) to compare it with"
    elif not (differ := differing_files(output, DEFAULT_MODEL_DIR)):
        verdict = "identical to the shipped model nlu/model/, file for file"
    elif inputs := input_differences(shipped, record):
        verdict = f"differs from the shipped model nlu/model/: trained from other inputs ({'; '.join(inputs)})"
    elif env := environment_differences(shipped, record):
        verdict = ("differs from the shipped model nlu/model/: it was trained in another environment, so the "
                   f"weights cannot match bit for bit ({'; '.join(env)})")
    else:
        verdict = (f"differs from the shipped model nlu/model/ in {', '.join(differ)} although inputs and environment "
                   "are the same: training was not reproducible here (a defect; please report it)")
    return (f"{verdict}\n"
            f"try it:  spatial-teach parse \"put the cup left of the plate\" --objects cup,plate --model {output}\n"
            f"measure: spatial-teach nlu eval --model {output}\n"
            "ship it: spatial-teach nlu train --replace   (rebuilds nlu/model/ in place)")
