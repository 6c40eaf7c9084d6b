"""The same kernels on a CUDA device agree with the CPU. Skipped, with the reason, without CUDA."""

import numpy as np
import pytest
import warp as wp
from conftest import SCENES

import warpsph

HAS_CUDA = any(d.is_cuda for d in wp.get_devices())
pytestmark = pytest.mark.skipif(not HAS_CUDA, reason="needs a CUDA device (Warp sees none on this machine)")


def test_lab_tube_cuda_matches_cpu():
    """Same equations, same order of neighbour summation within a thread up to the hash grid's
    cell order: results agree to round-off amplified over ~50 steps (1e-9 relative in float64)."""
    scene = warpsph.load_scene(SCENES / "sod.yaml")
    cpu = warpsph.run(scene, device="cpu")
    gpu = warpsph.run(scene, device="cuda:0")
    assert cpu.summary["steps"] == gpu.summary["steps"]
    scale = np.abs(cpu.final["density"]).max()
    assert np.abs(cpu.final["density"] - gpu.final["density"]).max() <= 1e-9 * scale
    for q in ("density", "velocity", "pressure"):
        assert gpu.summary["l1_errors"][q] == pytest.approx(cpu.summary["l1_errors"][q], rel=1e-6)
