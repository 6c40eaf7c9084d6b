"""What ``--resume`` accepts: the run's own scene, unchanged but for a few safe keys.

A resumed run continues the checkpoint's state with the checkpoint's scene (its resolved YAML is
stored in every checkpoint). OUT/scene.yaml describes the run, so it must agree with that scene:
an edited or malformed OUT/scene.yaml is refused (exit 2, naming it), so that a folder never holds
the outputs of one run next to the description of another. The keys of RESUME_KEYS may change on
resume, through ``--set`` (OUT/scene.yaml is then rewritten to match): they decide when the run
ends and how often it saves itself, not what it computed up to the checkpoint.
"""

from __future__ import annotations

import copy
from pathlib import Path

from warpsph.config.scene import Scene, resolve
from warpsph.config.yaml_safe import loads, read_text, short
from warpsph.errors import SceneError

#: Keys a resume may change (``--resume DIR --set time.t_end=...``).
RESUME_KEYS = (
    "time.t_end",
    "checkpoints.interval",
    "checkpoints.wall_interval",
    "checkpoints.keep",
    "integrator.max_steps",
)


def _without_resume_keys(data: dict) -> dict:
    out = copy.deepcopy(data)
    for dotted in RESUME_KEYS:
        section, key = dotted.split(".")
        out[section].pop(key, None)
    return out


def first_difference(a, b, prefix: str = "") -> str | None:
    """The dotted path of the first value that differs between two resolved scenes, or None."""
    if isinstance(a, dict) and isinstance(b, dict):
        for key in list(a) + [k for k in b if k not in a]:
            found = first_difference(a.get(key), b.get(key), f"{prefix}.{key}" if prefix else str(key))
            if found:
                return found
        return None
    return None if a == b else (prefix or "scene")


def resumable_scene(out_dir, ckpt, overrides: dict) -> Scene:
    """The scene to continue ``ckpt`` with: OUT/scene.yaml (which must match the checkpoint's
    scene outside RESUME_KEYS) with ``overrides`` of RESUME_KEYS applied. Raises SceneError for
    a missing, malformed or edited OUT/scene.yaml and for an override of any other key."""
    scene_path = Path(out_dir) / "scene.yaml"
    run_data = resolve(loads(ckpt.scene_yaml, f"{ckpt.path}: stored scene"))
    try:
        on_disk = resolve(loads(read_text(scene_path, "resolved scene"), str(scene_path)))
    except SceneError as exc:
        text = str(exc) if str(exc).startswith(str(scene_path)) else f"{scene_path}: {exc}"
        raise SceneError(f"{text} (the run's resolved scene is malformed; restore it to resume)") from None
    differs = first_difference(_without_resume_keys(on_disk), _without_resume_keys(run_data))
    if differs:
        raise SceneError(
            f"{scene_path}: {differs} differs from the run's checkpoint {Path(ckpt.path).name} (edited after the "
            f"run started?); restore it: a resume may change only {', '.join(RESUME_KEYS)}, with --set"
        )
    for key in overrides:
        if key not in RESUME_KEYS:
            shown = key if key.isprintable() and len(key) <= 80 else short(key, 80)
            raise SceneError(
                f"--set {shown}: cannot change on --resume (it changes what the run computed); "
                f"resumable keys: {', '.join(RESUME_KEYS)}"
            )
    scene = Scene(on_disk, scene_path)
    if overrides:
        scene = scene.with_overrides(overrides)
    if scene["integrator"]["max_steps"] <= ckpt.step:
        raise SceneError(
            f"integrator.max_steps: {scene['integrator']['max_steps']} is not beyond the checkpoint's step {ckpt.step}"
        )
    return scene  # the output writer rewrites OUT/scene.yaml if the overrides changed it
