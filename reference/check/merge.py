"""``nedyn merge``: the shards of a check (``nedyn check --shard K/N --json PART``) combined
into the result of the unsharded check, and its outputs and gate, as ``nedyn check``'s."""

from __future__ import annotations

import sys

from . import config as configuration
from . import output
from .cli import Settings, emit, outputs_checked
from .run import ModelResult

#: the options whose values name outputs: a merged command line takes the merge's
OUTPUT_OPTIONS = ("--json", "--report", "--junit", "--summary-md", "--baseline", "--error-growth")


def merge(args, argv: list) -> int:
    """Combine the shards' JSON files into the result of the unsharded check: the same
    records in the same order, so the same JSON file byte for byte (its command line is
    the shards' without --shard and with this command's outputs), then the same outputs
    and the same gate as ``nedyn check``."""
    from .report import results_from_json

    try:
        docs = _shards(args.parts)
        first = docs[0]
        command = _unsharded_command(first["command"], argv)
        recorded = first.get("settings") or {}
        settings = Settings(tuple(recorded.get("engines") or ()), recorded.get("mode") or "both",
                            recorded.get("samples") or 8, first["seed"], configuration.Config(), args.baseline,
                            args.error_growth or configuration.ERROR_GROWTH, None)
        old = outputs_checked(args, settings)
        parts = [(doc, doc["shard"]["models"]) for doc in docs]
        order = [m[k] for k in range(max(len(m) for _, m in parts)) for _, m in parts if k < len(m)]  # round robin
        by_label = {}
        for doc, _ in parts:
            for label, model in doc["models"].items():
                by_label[label] = (model, [r for r in doc["records"] if r.model == label])
        merged = [ModelResult(label, by_label[label][1], by_label[label][0]["lint"], by_label[label][0]["card"])
                  for label in order]
        text = output.to_json(merged, command, first["seed"], first.get("settings"), None, first["versions"])
        results, _ = results_from_json(text, "the merged shards")          # each model read again, for figures
        results.sort(key=lambda r: order.index(r.model))                   # the unsharded run's order
    except ValueError as e:
        print(f"nedyn: error: {e}", file=sys.stderr)
        return 2
    return emit(results, args, command, settings, old, recorded_versions=first["versions"])


def _shards(paths: list) -> list:
    """The shards' JSON documents, ordered by their index, checked to be one whole check."""
    docs = []
    for path in paths:
        try:
            with open(path) as f:
                doc = output.from_json(f.read(), path)
        except OSError as e:
            raise ValueError(f"{path}: cannot read: {e.strerror}") from None
        if not isinstance(doc.get("shard"), dict):
            raise ValueError(f"{path}: not the JSON of a shard (nedyn check --shard K/N --json FILE)")
        docs.append(doc)
    docs.sort(key=lambda d: d["shard"]["index"])
    count = docs[0]["shard"]["count"]
    indices = [d["shard"]["index"] for d in docs]
    if indices != list(range(1, count + 1)) or any(d["shard"]["count"] != count for d in docs):
        raise ValueError(f"the parts are shards {indices} of {sorted({d['shard']['count'] for d in docs})}: "
                         f"give every shard of one check once (1 to {count})")
    for d, path in zip(docs[1:], paths[1:]):
        for key in ("seed", "versions", "settings"):
            if d.get(key) != docs[0].get(key):
                raise ValueError(f"the shards differ in their {key}: they are not shards of one check")
        if _unsharded_command(d["command"], []) != _unsharded_command(docs[0]["command"], []):
            raise ValueError(f"the shards were run with other options: {d['command']} and {docs[0]['command']}")
    return docs


def _unsharded_command(command: list, merge_argv: list) -> list:
    """The shard's command line without --shard and its outputs, with the merge's outputs."""
    outputs = (*OUTPUT_OPTIONS, "--update-baseline")
    kept = [w for piece in _pieces(command) if piece[0].split("=", 1)[0] not in ("--shard", *outputs) for w in piece]
    given = [w for piece in _pieces(merge_argv) if piece[0].split("=", 1)[0] in outputs for w in piece]
    return kept + given


#: options that take no value
_FLAGS = ("--update-baseline", "--strict")


def _pieces(words: list) -> list:
    """The words of a command line in pieces: an option with its value ("--json F"), or one word."""
    pieces, k = [], 0
    while k < len(words):
        word = words[k]
        takes_value = word.startswith("--") and "=" not in word and word not in _FLAGS and k + 1 < len(words)
        pieces.append(words[k:k + 2] if takes_value else [word])
        k += 2 if takes_value else 1
    return pieces
