"""post/wall_layer.py against a field whose layer is known exactly."""
import math

import numpy as np
import pytest

from stirsph.post.wall_layer import layer_from_fields


def ring_field(omega, frac, travel, R=2.5e-3, dx=5e-4, centre=(0.011, 0.01)):
    """Particles on rings about the pin; the first ring (r - R = dx / 2) turns at ``frac`` of the
    rim speed in the pin's sense, the others at rest in the tool's frame; every particle also
    moves with ``travel``."""
    x, v, mu = [], [], []
    for k, r in enumerate((R + 0.5 * dx, R + 1.5 * dx, R + 2.5 * dx)):
        for th in np.linspace(0.0, 2 * math.pi, 60, endpoint=False):
            e_r = np.array([math.cos(th), math.sin(th)])
            e_t = np.array([-e_r[1], e_r[0]])
            x.append(np.array(centre) + r * e_r)
            u = frac * omega * R if k == 0 else 0.0
            v.append(u * e_t + np.asarray(travel))
            mu.append(2e5 + 1e3 * k + th)
    return np.array(x), np.array(v), np.array(mu)


@pytest.mark.parametrize("omega", [20.0, -20.0])
def test_first_layer_speed_and_wall_length(omega):
    R, dx, travel, torque = 2.5e-3, 5e-4, np.array([2e-3, 0.0]), 6000.0
    x, v, mu = ring_field(omega, 0.4, travel, R=R, dx=dx)
    T = np.full(len(x), 480.0)
    T[5] = 501.5
    lay = layer_from_fields(x, v, mu, T, centre=(0.011, 0.01), radius=R, omega=omega,
                            travel=travel, dx=dx, torque=torque, t=2.0, mu_floor=1.5e5)
    tau = torque / (2 * math.pi * R ** 2)
    assert lay.first_layer_speed == pytest.approx(0.4, rel=1e-12)
    assert lay.wall_shear == pytest.approx(tau, rel=1e-12)
    assert lay.mu_first == 2e5 and lay.T_first_C == 501.5
    assert lay.l_wall == pytest.approx(abs(omega) * R * 2e5 / tau, rel=1e-12)
    assert lay.l_floor == pytest.approx(abs(omega) * R * 1.5e5 / tau, rel=1e-12)
    assert "40% of the rim speed" in lay.text()


def test_no_particle_next_to_the_pin_is_an_error():
    x, v, mu = ring_field(20.0, 0.4, [0.0, 0.0])
    with pytest.raises(ValueError, match="within dx"):
        layer_from_fields(x + 1.0, v, mu, np.zeros(len(x)), centre=(0.011, 0.01), radius=2.5e-3,
                          omega=20.0, travel=[0.0, 0.0], dx=5e-4, torque=1.0, t=0.0, mu_floor=None)
