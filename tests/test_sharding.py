"""Wall terms on arrays sharded over 4 CPU devices give the one-device results.

``--xla_force_host_platform_device_count`` must be set before JAX starts, so the check runs in a
fresh interpreter.
"""

import os
import subprocess
import sys
import textwrap

SCRIPT = textwrap.dedent(
    """
    import jax
    jax.config.update("jax_enable_x64", True)
    import numpy as np
    import jax.numpy as jnp
    from jax.sharding import Mesh, NamedSharding, PartitionSpec as P
    import jaxbc

    devices = jax.devices()
    assert len(devices) == 4, devices
    mesh = Mesh(np.array(devices), ("faces",))
    faces = NamedSharding(mesh, P("faces"))

    n = 8 * 2560  # wall faces: enough for the exact path's blocked evaluation to engage
    rng = np.random.default_rng(1)
    u = rng.normal(0.0, 0.5, n)            # signed slip, m/s
    theta = rng.uniform(1e-4, 0.05, n)     # granular temperature
    alpha = rng.uniform(0.05, 0.55, n)
    mu = rng.uniform(0.05, 1.0, n)
    e_w = rng.uniform(0.6, 1.0, n)
    dudn = rng.normal(0.0, 50.0, n)
    r = np.abs(u) / np.sqrt(3 * theta)
    k = 3.5 * mu * (1 + e_w)

    def terms(r, k, u, theta, alpha, mu, e_w, dudn):
        kw = dict(rho_p=2500.0, alpha_max=0.65)
        return dict(
            phi_exact=jaxbc.effective_specularity(r, k, method="exact"),
            phi_fit=jaxbc.effective_specularity(r, k, method="fit"),
            phi=jaxbc.specularity(u, theta, mu=mu, e_w=e_w),
            phi_u_spin=jaxbc.specularity_times_slip(u, theta, mu=mu, e_w=e_w, d_p=1e-3, dudn=dudn),
            stress=jaxbc.collisional_wall_stress(u, theta, alpha, mu=mu, e_w=e_w, **kw),
            stress_phi=jaxbc.collisional_wall_stress(u, theta, alpha, phi=0.3, **kw),
            dissipation=jaxbc.wall_dissipation(u, theta, alpha, e_w=e_w, **kw),
            flux=jaxbc.granular_energy_flux(u, theta, alpha, mu=mu, e_w=e_w, **kw),
        )

    args = (r, k, u, theta, alpha, mu, e_w, dudn)
    one = jax.jit(terms)(*[jax.device_put(a, devices[0]) for a in args])
    sharded_args = [jax.device_put(a, faces) for a in args]
    many = jax.jit(terms, out_shardings=faces)(*sharded_args)
    plain = jax.jit(terms)(*sharded_args)  # default propagation: same values
    eps = np.finfo(np.float64).eps
    for name, ref in one.items():
        out = many[name]
        assert out.sharding.is_equivalent_to(faces, out.ndim), (name, out.sharding)
        assert len(out.addressable_shards) == 4
        # default propagation keeps the face sharding too (no gather anywhere)
        assert plain[name].sharding.is_equivalent_to(faces, out.ndim), (name, plain[name].sharding)
        a = np.asarray(ref)
        assert np.all(np.isfinite(a)), name
        for b in (np.asarray(out), np.asarray(plain[name])):
            # bit-identical, or within a few ulps where XLA fuses the partitioned program
            # differently
            rel = np.max(np.abs(a - b) / np.abs(a))
            assert rel <= 8 * eps, (name, rel)
    for name in ("phi_fit", "stress", "stress_phi", "dissipation", "flux"):
        assert np.array_equal(np.asarray(one[name]), np.asarray(many[name])), name
    # eager (un-jitted) calls on sharded arrays run too
    eager = jaxbc.wall_dissipation(sharded_args[2], sharded_args[3], sharded_args[4],
                                   rho_p=2500.0, alpha_max=0.65, e_w=sharded_args[6])
    np.testing.assert_allclose(np.asarray(eager), np.asarray(one["dissipation"]), rtol=1e-12)
    # shard_map: each device evaluates its own faces, no communication
    f = jax.shard_map(lambda r, k: jaxbc.effective_specularity(r, k, method="exact"),
                      mesh=mesh, in_specs=(P("faces"), P("faces")), out_specs=P("faces"))
    got, ref = np.asarray(jax.jit(f)(*sharded_args[:2])), np.asarray(one["phi_exact"])
    assert np.max(np.abs(got - ref) / ref) <= 8 * eps, np.max(np.abs(got - ref) / ref)
    print("OK")
    """
)


def test_sharded_wall_terms_match_one_device():
    env = dict(os.environ)
    env["XLA_FLAGS"] = (
        env.get("XLA_FLAGS", "") + " --xla_force_host_platform_device_count=4"
    ).strip()
    env["JAX_PLATFORMS"] = "cpu"
    proc = subprocess.run(
        [sys.executable, "-c", SCRIPT], env=env, capture_output=True, text=True, timeout=300
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert proc.stdout.strip().endswith("OK")
