"""What differs between two resolved scenes, as the dotted paths ``--set`` takes
(``grid.dx``, ``loads.0.value``), and the labels that name runs by it.

Two values differ unless they are equal, NaN equal to NaN (an unset number). A list of
another length, or a section present in one scene only, is one difference at its own path.
"""

import math

from pdflow.scene.schema import shown


def same(a, b):
    """Equal, NaN equal to NaN (an unset number), true and 1 not (a flag is no number)."""
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    if isinstance(a, bool) or isinstance(b, bool):
        return a is b
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    return a == b


def scene_differences(a, b, path=""):
    """[(dotted path, value in a, value in b)] of every leaf where the scenes differ, in the
    scenes' order; a list of numbers or words is one leaf."""
    if isinstance(a, dict) and isinstance(b, dict):
        found = []
        for key in list(a) + [k for k in b if k not in a]:
            sub = f"{path}.{key}" if path else str(key)
            if key in a and key in b:
                found += scene_differences(a[key], b[key], sub)
            else:
                found.append((sub, a.get(key), b.get(key)))
        return found
    if isinstance(a, list) and isinstance(b, list) and len(a) == len(b) and \
            any(isinstance(v, dict) for v in a + b):
        return [found for k, (x, y) in enumerate(zip(a, b))
                for found in scene_differences(x, y, f"{path}.{k}")]
    return [] if same(a, b) else [(path, a, b)]


def value_text(value):
    """A scene value as a user writes it in YAML: 0.005, [0.0, 1.0], true, null."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return f"{value:g}"
    return shown(value)


#: differences a label leaves out: they say nothing of what a run computed
UNLABELLED = ("description",)


def run_labels(scenes, extras=None, names=None, most=3):
    """One label per scene naming what sets it apart from the others ("grid.dx = 0.005"),
    and a title naming it for all ("grid.dx = 0.005 / 0.0025"). Without a difference in
    the scenes, the ``extras`` (one dict per run, e.g. {"mpi_size": 2}) that differ name
    them, else ``names``. At most ``most`` paths per label."""
    paths = []
    for other in scenes[1:]:
        for path, _, _ in scene_differences(scenes[0], other):
            if path not in paths and path.split(".")[0] not in UNLABELLED:
                paths.append(path)
    values = [[value_at(scene, path) for path in paths[:most]] for scene in scenes]
    if not paths and extras:
        keys = [key for key in extras[0] if any(not same(e[key], extras[0][key])
                                                for e in extras)]
        paths, values = keys, [[e[key] for key in keys] for e in extras]
    if not paths:
        names = names or [f"run {k + 1}" for k in range(len(scenes))]
        return list(names), ""
    shown_paths = paths[:most]
    labels = [", ".join(f"{p} = {value_text(v)}" for p, v in zip(shown_paths, row))
              for row in values]
    title = ", ".join(f"{p} = " + " / ".join(value_text(row[k]) for row in values)
                      for k, p in enumerate(shown_paths))
    return labels, title + (f" (and {len(paths) - most} more)" if len(paths) > most else "")


def value_at(scene, dotted):
    """The value at a dotted path (list indices as numbers), None where there is none."""
    value = scene
    for part in dotted.split("."):
        if isinstance(value, dict):
            value = value.get(part)
        elif isinstance(value, list) and part.isdigit() and int(part) < len(value):
            value = value[int(part)]
        else:
            return None
    return value
