"""`spatial-teach nlu train|info|eval`: build, inspect and measure the language pipeline."""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="nlu_command", required=True, metavar="ACTION")
    t = sub.add_parser("train", help="train the role NER from templates/ (about a minute)")
    t.add_argument("--output", type=Path, default=None, help="model directory (default: the packaged nlu/model)")
    t.add_argument("--templates", type=Path, default=None, help="templates directory (default: templates/)")
    t.add_argument("--seed", type=int, default=0)
    t.add_argument("--n-train", type=int, default=4000, help="synthesised training sentences")
    t.add_argument("--n-dev", type=int, default=400, help="synthesised dev sentences")
    t.add_argument("--max-steps", type=int, default=None, help="cap on training steps (default: config.cfg)")
    i = sub.add_parser("info", help="what the model was trained from, and whether it is stale")
    i.add_argument("--model", type=Path, default=None)
    e = sub.add_parser("eval", help="exact-match accuracy per relation on a labelled JSON Lines file")
    e.add_argument("--data", type=Path, default=None, help="default: tests/data/nlu_heldout.jsonl of this checkout")
    e.add_argument("--model", type=Path, default=None)
    e.add_argument("--errors", action="store_true", help="also list every wrong line")


def run(args: argparse.Namespace) -> int:
    from nlu.train import DEFAULT_MODEL_DIR, TrainingSettings, is_stale, read_record, train_model

    if args.nlu_command == "train":
        settings = TrainingSettings(seed=args.seed, n_train=args.n_train, n_dev=args.n_dev, max_steps=args.max_steps)
        output = args.output or DEFAULT_MODEL_DIR
        trained = train_model(output, args.templates, settings)
        print(f"model written to {output}")
        print(json.dumps({k: trained[k] for k in ("templates_sha256", "seed", "n_train", "dev_scores")}, indent=2))
        return 0
    if args.nlu_command == "info":
        model = args.model or DEFAULT_MODEL_DIR
        record = read_record(model)
        if record is None:
            print(f"no trained model at {model}; run `spatial-teach nlu train`")
            return 1
        print(json.dumps(record, indent=2, sort_keys=True))
        stale = is_stale(model)
        print("stale: templates or config changed since training; run `spatial-teach nlu train`" if stale
              else "up to date with templates/")
        return 1 if stale else 0
    if args.nlu_command == "eval":
        from nlu.heldout import evaluate, format_report, read_labelled
        from nlu.understander import SpacyUnderstander

        from agent.core.paths import ROOT

        understander = SpacyUnderstander(model_path=args.model)
        understander.setup()
        report = evaluate(understander, read_labelled(args.data or ROOT / "tests" / "data" / "nlu_heldout.jsonl"))
        print(format_report(report, show_errors=args.errors))
        return 0
    return 2
