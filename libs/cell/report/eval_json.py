"""Reading the JSON results of a `trackpick eval` command for the plot scripts beside it."""
import json


def read_eval_json(path, command, list_key, what="results"):
    """The results object of `trackpick eval COMMAND` at `path`, whose `list_key` is a list.

    Exits with a message naming the file when it cannot be read or is not such results.
    """
    try:
        with open(path) as f:
            j = json.load(f)
    except (OSError, ValueError) as e:
        raise SystemExit(f"{path}: cannot read the {what} ({e})")
    if not isinstance(j, dict) or not isinstance(j.get(list_key), list):
        raise SystemExit(f"{path}: not `trackpick eval {command}` results (no '{list_key}' list)")
    return j
