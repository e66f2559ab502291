#!/usr/bin/env python3
"""DISORT (CDISORT 2.1.3 through pydisort) on the finite slabs of tests/slab_reference.rs.

Recorded once into disort_slab.json; tests/disort_slab.rs runs the current droplet code
against the recorded numbers (no Python in the tests) and checks the tests' own
adding-doubling solver against them.

Geometry (as droplet's SlabSpec): one homogeneous layer of optical thickness tau and
single-scattering albedo omega, no surface (albedo 0), a collimated beam of irradiance 1
on a plane normal to it (fbeam = 1) at cosine mu0, no diffuse light. Outputs:
  R = upward flux at the top / mu0, T = total downward flux at the bottom / mu0 (direct
  included), radiances per unit fbeam leaving the top at +mu and the bottom at -mu.
Azimuths 0 and 90 degrees only: at 90 degrees cos(phi - phi0) = 0, so the result does not
depend on whether an azimuth names the direction of travel or of arrival.

Run (about a second; pydisort brings torch, so keep it out of the tests):
  python3 -m venv /work/venv-disort && /work/venv-disort/bin/pip install pydisort
  /work/venv-disort/bin/python validation/peers/disort_slab.py
"""

import json
import os

import numpy as np
import torch
import pydisort
from pydisort import Disort, DisortOptions, scattering_moments

NSTR = 64  # streams; the HG moments g^l fall below 1e-9 long before l = 64 for g <= 0.7

CASES = [
    # name, phase, g, omega, tau, mu0, mu, phi_deg
    ("isotropic_w0.9_tau1", "isotropic", 0.0, 0.9, 1.0, 0.6, 0.5, 0.0),
    ("isotropic_w1_tau4", "isotropic", 0.0, 1.0, 4.0, 1.0, 0.3, 0.0),
    ("hg0.7_w0.99_tau2_phi90", "hg", 0.7, 0.99, 2.0, 0.8, 0.6, 90.0),
    ("hg0.5_w0.8_tau1_phi90", "hg", 0.5, 0.8, 1.0, 0.5, 0.9, 90.0),
    ("hg-0.3_w0.95_tau0.5_phi90", "hg", -0.3, 0.95, 0.5, 0.7, 0.4, 90.0),
]


def run(phase, g, omega, tau, mu0, mu, phi_deg):
    op = DisortOptions().flags("usrtau,usrang,lamber,quiet")
    op.ds().nlyr = 1
    op.ds().nstr = NSTR
    op.ds().nmom = NSTR
    op.ds().nphase = NSTR
    op.user_tau(np.array([0.0, tau]))
    op.user_mu(np.array([-mu, mu]))
    op.user_phi(np.array([phi_deg]))
    ds = Disort(op)
    nprop = 2 + NSTR
    prop = torch.zeros((1, nprop), dtype=torch.float64)
    prop[0, 0] = tau
    prop[0, 1] = omega
    if phase == "isotropic":
        prop[0, 2:] = scattering_moments(NSTR, "isotropic")
    else:
        prop[0, 2:] = scattering_moments(NSTR, "henyey-greenstein", g)
    bc = {
        "umu0": torch.tensor([mu0], dtype=torch.float64),
        "phi0": torch.tensor([0.0], dtype=torch.float64),
        "albedo": torch.tensor([0.0], dtype=torch.float64),
        "fluor": torch.tensor([0.0], dtype=torch.float64),
        "fisot": torch.tensor([0.0], dtype=torch.float64),
        "fbeam": torch.tensor([1.0], dtype=torch.float64),
    }
    flx = ds.forward(prop, **bc)  # (nwave, ncol, ntau, 2): up, total down
    rad = ds.gather_rad()  # (nwave, ncol, nphi, ntau, numu)
    up_top = float(flx[0, 0, 0, 0])
    down_bottom = float(flx[0, 0, 1, 1])
    return {
        "reflectance": up_top / mu0,
        "transmittance": down_bottom / mu0,
        "radiance_up": float(rad[0, 0, 0, 0, 1]),
        "radiance_down": float(rad[0, 0, 0, 1, 0]),
    }


def main():
    out = {
        "about": __doc__.strip().splitlines()[0],
        "pydisort": pydisort.__version__,
        "streams": NSTR,
        "cases": [],
    }
    for name, phase, g, omega, tau, mu0, mu, phi in CASES:
        r = run(phase, g, omega, tau, mu0, mu, phi)
        out["cases"].append(
            {"name": name, "phase": phase, "g": g, "omega": omega, "tau": tau, "mu0": mu0,
             "mu": mu, "phi_deg": phi, **r}
        )
        print(name, r)
    path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "disort_slab.json")
    with open(path, "w") as f:
        json.dump(out, f, indent=1)
        f.write("\n")


if __name__ == "__main__":
    main()
