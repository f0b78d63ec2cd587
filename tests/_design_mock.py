"""An analytic stand-in for the elastomer models (tests of the design machinery only).

Smooth closed forms with the qualitative behaviour of docs/physics.md sections 2-3: +-alpha tubes extend
below ~35 deg and contract above; a one-family tube twists with tau < 0 and has a limit pressure
that falls with alpha; kappa(P) grows with P and falls with alpha.
"""

import jax.numpy as jnp

from softjax.actuator.segments import Response


class MockModels:
    Ri = 6.35
    phi_bar = float(jnp.deg2rad(35.0))

    @staticmethod
    def _g(alpha):
        return 0.5 / (1.0 + 10.0 * jnp.sin(alpha) ** 2)

    def limit(self, alpha):
        return 0.05 + 0.2 * jnp.cos(alpha) ** 8  # MPa

    def respond(self, kind, alpha, pressure):
        P = jnp.asarray(pressure, float)
        if kind == "bending":
            return Response(1.0 + 0 * P, 0 * P, P * self._g(alpha) * (1.0 + P), P >= 0)
        lam = 1.0 + 20.0 * P * (jnp.sin(jnp.deg2rad(35.3)) ** 2 - jnp.sin(alpha) ** 2) * (1.0 + 2.0 * P)
        if kind == "twisting":
            tau = -P * 0.3 * jnp.sin(2.0 * alpha) * (1.0 + 3.0 * P)
            ok = P < self.limit(alpha)
            # past the limit the "solver" returns garbage, as a non-converged solve may
            return Response(jnp.where(ok, lam, jnp.nan), jnp.where(ok, tau, jnp.nan), 0 * P, ok)
        return Response(lam, 0 * P, 0 * P, P >= 0)

    def line_length(self, kind, alpha, resp, l0, follow):
        if kind != "bending":
            return resp.lambda_z * l0
        psi = resp.kappa * l0
        if follow == "top":
            return l0 + self.Ri * psi * (jnp.cos(self.phi_bar) + 1.0)
        return l0 - self.Ri * psi * (1.0 - jnp.cos(self.phi_bar))

    def bend_pressure(self, alpha, kappa):
        return 0.5 * (-1.0 + jnp.sqrt(1.0 + 4.0 * kappa / self._g(alpha)))
