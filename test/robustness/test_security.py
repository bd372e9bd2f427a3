"""What the PyPI ROS 2 wheels used here cannot do: DDS security. The rmw_fastrtps wheel's Fast DDS is built
without the security plugins (HAVE_SECURITY 0), so with ``ROS_SECURITY_STRATEGY=Enforce`` a node refuses to
start instead of silently running unprotected (see README.md, "DDS security (SROS2)", for a full ROS install)."""

from __future__ import annotations

import subprocess

import pytest

from evtol_wind_planner.nodes.client import executable, node_env

from robust_helpers import domain_for

FILES = ("identity_ca.cert.pem", "cert.pem", "key.pem", "permissions_ca.cert.pem", "governance.p7s",
         "permissions.p7s")


@pytest.mark.timeout(120)
def test_enforced_security_refuses_to_start_without_security_in_the_wheel(tmp_path):
    enclave = tmp_path / "keystore" / "enclaves"
    enclave.mkdir(parents=True)
    for f in FILES:   # placeholders: the wheel fails before it would read them
        (enclave / f).write_text("placeholder\n")
    env = node_env(domain_for("security"))
    env.update(ROS_SECURITY_ENABLE="true", ROS_SECURITY_STRATEGY="Enforce",
               ROS_SECURITY_KEYSTORE=str(tmp_path / "keystore"))
    p = subprocess.run([executable("wind_field_node")], env=env, capture_output=True, text=True, timeout=60)
    out = p.stdout + p.stderr
    print(out)
    assert p.returncode == 2
    assert "wind_field_source: " in out and "doesn't have the security libraries" in out
    assert "Traceback" not in out
