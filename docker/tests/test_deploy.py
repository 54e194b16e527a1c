"""The deployment files agree with each other and with the service they deploy.

No docker engine or cluster is needed: the Dockerfile, compose file, HAProxy config and Kubernetes
manifests are parsed and checked against docker/graspd.toml (the port in its `bind`, its grace and
timeouts), openapi/openapi.json (every health-check path is a GET route), the server's settings keys
(src/service/settings.rs) and one another (labels, names, ports, the uid). The Kubernetes manifests
are also validated against the Kubernetes JSON schemas (kubernetes-validate, strict).

The live tests need a graspd binary ($GRASPD_BIN, else target/release/graspd) and `haproxy`: the
health-check script against a running server, the server started with each settings file, and the
committed HAProxy config (its backend pointed at three local servers) balancing and failing over,
also under load (one replica drained with SIGTERM, another killed with SIGKILL and restarted, raw
and clients/python threads sending; the figures printed, `pytest -rP` shows them).
Without them they are skipped, unless DEPLOY_REQUIRE_LIVE=1 (docker/ci.sh sets it) makes that a
failure.
"""

from __future__ import annotations

import json
import os
import re
import shlex
import shutil
import signal
import socket
import subprocess
import tempfile
import time
import tomllib
import threading
import urllib.error
import urllib.request
from collections import Counter
from pathlib import Path

import pytest
import yaml

REPO = Path(__file__).resolve().parents[2]
DOCKER = REPO / "docker"
K8S = DOCKER / "k8s"
REQUIRE_LIVE = os.environ.get("DEPLOY_REQUIRE_LIVE") == "1"


# ---------------------------------------------------------------------------------------------
# Loading the files


def settings() -> dict:
    with open(DOCKER / "graspd.toml", "rb") as f:
        return tomllib.load(f)


def bind_port(toml_settings: dict) -> int:
    host, _, port = toml_settings["bind"].rpartition(":")
    assert host, f"bind {toml_settings['bind']!r} has no host part"
    return int(port)


SERVICE_PORT = bind_port(settings())


def openapi_get_paths() -> set[str]:
    doc = json.loads((REPO / "openapi/openapi.json").read_text(encoding="utf-8"))
    return {path for path, ops in doc["paths"].items() if "get" in ops}


def server_setting_keys() -> set[str]:
    """The keys the server accepts, read from the `KEYS` list in src/service/settings.rs."""
    source = (REPO / "src/service/settings.rs").read_text(encoding="utf-8")
    match = re.search(r"pub const KEYS: &\[&str\] = &\[(.*?)\];", source, re.S)
    assert match, "no KEYS list in src/service/settings.rs"
    keys = set(re.findall(r'"([a-z_]+)"', match.group(1)))
    assert "bind" in keys and "api_keys" in keys, keys
    return keys


def compose() -> dict:
    return yaml.safe_load((DOCKER / "compose.yaml").read_text(encoding="utf-8"))


def k8s_documents() -> list[tuple[Path, dict]]:
    docs = []
    for path in sorted(K8S.glob("*.yaml")):
        if path.name == "kustomization.yaml":
            continue
        for doc in yaml.safe_load_all(path.read_text(encoding="utf-8")):
            if doc is not None:
                docs.append((path, doc))
    return docs


def k8s_one(kind: str) -> dict:
    found = [doc for _, doc in k8s_documents() if doc.get("kind") == kind]
    assert len(found) == 1, f"expected one {kind}, found {len(found)}"
    return found[0]


def deployment_container() -> dict:
    containers = k8s_one("Deployment")["spec"]["template"]["spec"]["containers"]
    graspd = [c for c in containers if c["name"] == "graspd"]
    assert len(graspd) == 1, f"expected one container named graspd in {containers}"
    return graspd[0]


def container_port(name_or_number) -> int:
    """A probe's or the Service's port, by number or by the container port's name."""
    if isinstance(name_or_number, int):
        return name_or_number
    ports = {p["name"]: p["containerPort"] for p in deployment_container()["ports"] if "name" in p}
    assert name_or_number in ports, f"port name {name_or_number!r} is not a container port ({ports})"
    return ports[name_or_number]


def configmap_toml() -> dict:
    data = k8s_one("ConfigMap")["data"]
    assert list(data) == ["graspd.toml"], f"ConfigMap keys {list(data)}"
    return tomllib.loads(data["graspd.toml"])


def example_secret() -> dict:
    docs = list(yaml.safe_load_all((K8S / "secret.example.yaml").read_text(encoding="utf-8")))
    assert len(docs) == 1 and docs[0]["kind"] == "Secret"
    return docs[0]


class Dockerfile:
    """Instructions (continuations joined, comments dropped) grouped into stages."""

    def __init__(self, text: str):
        instructions: list[tuple[str, str]] = []
        pending = ""
        for raw in text.splitlines():
            line = raw.strip()
            if line.startswith("#") or (not line and not pending):
                continue
            if line.endswith("\\"):
                pending += line[:-1].strip() + " "
                continue
            pending += line
            if pending.strip():
                word, _, rest = pending.strip().partition(" ")
                instructions.append((word.upper(), rest.strip()))
            pending = ""
        self.args: dict[str, str] = {}
        self.stages: list[dict] = []
        for word, rest in instructions:
            if word == "FROM":
                parts = rest.split()
                name = parts[2] if len(parts) == 3 and parts[1].upper() == "AS" else None
                self.stages.append({"image": self.expand(parts[0]), "name": name, "body": []})
            elif not self.stages and word == "ARG":
                key, _, default = rest.partition("=")
                self.args[key] = default
            else:
                assert self.stages, f"{word} before the first FROM"
                self.stages[-1]["body"].append((word, rest))

    def expand(self, text: str) -> str:
        return re.sub(r"\$\{(\w+)\}", lambda m: self.args.get(m.group(1), m.group(0)), text)

    def final(self) -> dict:
        return self.stages[-1]

    def stage(self, name: str) -> dict:
        found = [s for s in self.stages if s["name"] == name]
        assert len(found) == 1, f"no single stage named {name!r}"
        return found[0]

    @staticmethod
    def values(stage: dict, word: str) -> list[str]:
        return [rest for w, rest in stage["body"] if w == word]


def dockerfile() -> Dockerfile:
    return Dockerfile((DOCKER / "Dockerfile").read_text(encoding="utf-8"))


def exec_form(text: str) -> list[str]:
    """The argument list of an instruction in exec form (`["a", "b"]`) or shell form."""
    text = text.strip()
    if text.startswith("["):
        return json.loads(text)
    return shlex.split(text)


def haproxy_sections() -> list[tuple[str, str, list[list[str]]]]:
    """(section keyword, name, directives as word lists) of docker/haproxy.cfg."""
    sections: list[tuple[str, str, list[list[str]]]] = []
    for raw in (DOCKER / "haproxy.cfg").read_text(encoding="utf-8").splitlines():
        line = raw.split("#", 1)[0].rstrip()
        if not line.strip():
            continue
        words = line.split()
        if not raw[0].isspace():
            sections.append((words[0], words[1] if len(words) > 1 else "", []))
        else:
            assert sections, f"directive outside a section: {raw!r}"
            sections[-1][2].append(words)
    return sections


def haproxy_section(keyword: str, name: str | None = None) -> list[list[str]]:
    found = [d for k, n, d in haproxy_sections() if k == keyword and (name is None or n == name)]
    assert len(found) == 1, f"expected one `{keyword} {name or ''}` section, found {len(found)}"
    return found[0]


def haproxy_backend_name() -> str:
    frontends = [d for k, _, d in haproxy_sections() if k == "frontend"]
    assert len(frontends) == 1, "expected one frontend"
    backends = [d[1] for d in frontends[0] if d[0] == "default_backend"]
    assert len(backends) == 1, "the frontend names no default_backend"
    return backends[0]


def haproxy_seconds(value: str) -> float:
    match = re.fullmatch(r"(\d+)(ms|s|m)?", value)
    assert match, f"timeout {value!r}"
    return int(match.group(1)) * {"ms": 0.001, "s": 1, "m": 60, None: 0.001}[match.group(2)]


def haproxy_timeout(name: str) -> float:
    values = [d[2] for d in haproxy_section("defaults") if d[:2] == ["timeout", name]]
    assert len(values) == 1, f"no single `timeout {name}` in defaults"
    return haproxy_seconds(values[0])


def healthcheck_script_defaults() -> tuple[int, str]:
    """The port and path docker/healthcheck.sh checks when given no arguments."""
    text = (DOCKER / "healthcheck.sh").read_text(encoding="utf-8")
    port = re.search(r"^default_port=(\d+)$", text, re.M)
    path = re.search(r'^path="\$\{2:-([^}]+)\}"$', text, re.M)
    assert port and path, "healthcheck.sh: no default_port=... or path=... line"
    return int(port.group(1)), path.group(1)


def duration_seconds(value: str) -> float:
    """A compose duration such as `35s`, `1m30s` or `500ms`."""
    total = 0.0
    units = {"h": 3600, "m": 60, "s": 1, "ms": 0.001, "us": 1e-6}
    parts = re.findall(r"(\d+(?:\.\d+)?)(ms|us|h|m|s)", value)
    assert parts and "".join(n + u for n, u in parts) == value, f"duration {value!r}"
    for number, unit in parts:
        total += float(number) * units[unit]
    return total


# ---------------------------------------------------------------------------------------------
# Syntax and file hygiene


def test_every_yaml_file_parses_and_every_kubernetes_document_names_its_kind():
    files = sorted(DOCKER.rglob("*.yaml")) + sorted(DOCKER.rglob("*.yml"))
    assert DOCKER / "compose.yaml" in files and len(files) >= 8, files
    for path in files:
        docs = [d for d in yaml.safe_load_all(path.read_text(encoding="utf-8")) if d is not None]
        assert docs, f"{path} holds no YAML document"
        assert all(isinstance(d, dict) for d in docs), f"{path}: a document is not a mapping"
    for path, doc in k8s_documents():
        for key in ("apiVersion", "kind", "metadata"):
            assert key in doc, f"{path.name}: no {key}"
        assert doc["metadata"].get("name"), f"{path.name}: no metadata.name"


def test_the_dockerignore_keeps_build_output_history_and_local_secrets_out():
    lines = {
        line.strip()
        for line in (REPO / ".dockerignore").read_text(encoding="utf-8").splitlines()
        if line.strip() and not line.startswith("#")
    }
    for needed in ("target/", ".git/", "docker/.env"):
        assert needed in lines, f".dockerignore lacks {needed}"
    # The build needs the workspace: none of its inputs may be ignored.
    for kept in ("src", "Cargo.toml", "Cargo.lock", "clients", "docker", "tests"):
        assert not {kept, kept + "/", "/" + kept}.intersection(lines), f".dockerignore drops {kept}"


def test_every_shell_script_passes_bash_syntax_check():
    scripts = sorted(DOCKER.glob("*.sh")) + sorted((REPO / "clients/curl").glob("*.sh"))
    assert len(scripts) >= 10, scripts
    for script in scripts:
        result = subprocess.run(["bash", "-n", str(script)], capture_output=True, text=True)
        assert result.returncode == 0, f"{script}: {result.stderr}"


# ---------------------------------------------------------------------------------------------
# Dockerfile


def test_dockerfile_builds_in_a_named_rust_stage_with_a_locked_release_build():
    df = dockerfile()
    build = df.stage("build")
    assert build["image"].startswith("rust:"), build["image"]
    runs = " ".join(df.values(build, "RUN"))
    assert re.search(r"cargo build --release --locked\b", runs), runs
    assert len(df.stages) >= 2 and df.final() is not build, "the build stage is also the final one"


def test_dockerfile_runtime_is_slim_debian_of_the_same_release_as_the_build():
    df = dockerfile()
    build, final = df.stage("build"), df.final()
    release = re.search(r"-(bookworm|trixie|bullseye)\b", build["image"])
    assert release, f"the build image {build['image']} names no Debian release"
    assert final["image"] == f"debian:{release.group(1)}-slim", (
        f"runtime {final['image']} is not the slim Debian of the build's {release.group(1)} (glibc)"
    )
    copies = df.values(final, "COPY")
    assert any(c.startswith("--from=binary ") and "graspd" in c for c in copies), copies


def test_dockerfile_runtime_takes_the_binary_from_the_build_stage_or_a_prebuilt_one_alike():
    # One runtime stage for both: GRASPD_BINARY=build (default, compiled in the image) or
    # prebuilt (docker/ci.sh with CI's release build), so the stage CI tests is the one shipped.
    df = dockerfile()
    assert df.args.get("GRASPD_BINARY") == "build", df.args
    binary = df.stage("binary")
    assert binary["image"] == "build" and not binary["body"], binary  # ${GRASPD_BINARY}, expanded
    assert "FROM ${GRASPD_BINARY} AS binary" in (DOCKER / "Dockerfile").read_text(encoding="utf-8")
    prebuilt = df.stage("prebuilt")
    assert prebuilt["image"] == "scratch", prebuilt
    assert Dockerfile.values(prebuilt, "COPY") == ["prebuilt/graspd prebuilt/graspd.debug /out/"]
    # Both ways strip the binary with the same script, its line tables kept out of the image.
    runs = " ".join(df.values(df.stage("build"), "RUN"))
    assert "docker/split-debug.sh target/release/graspd /out" in runs, runs
    assert (DOCKER / "split-debug.sh").is_file()
    ci = (DOCKER / "image-ci.sh").read_text(encoding="utf-8")
    assert "docker/split-debug.sh" in ci and "--build-arg GRASPD_BINARY=prebuilt" in ci
    final = df.final()
    assert final["name"] == "runtime" and not any("debug" in c for c in df.values(final, "COPY"))


def test_dockerfile_needs_no_frontend_image():
    # `# syntax=` makes BuildKit fetch a frontend image first: no build without a registry.
    first = (DOCKER / "Dockerfile").read_text(encoding="utf-8").splitlines()[0]
    assert not re.match(r"#\s*syntax\s*=", first, re.I), first


def test_dockerfile_final_stage_runs_as_a_numeric_non_root_user():
    users = Dockerfile.values(dockerfile().final(), "USER")
    assert users, "the final stage sets no USER (it would run as root)"
    uid, _, gid = users[-1].partition(":")
    assert uid.isdigit() and int(uid) != 0, f"USER {users[-1]} is not a numeric non-root uid"
    assert not gid or (gid.isdigit() and int(gid) != 0), f"USER {users[-1]}: group"


def test_dockerfile_final_stage_has_a_healthcheck_running_the_copied_script():
    final = dockerfile().final()
    checks = Dockerfile.values(final, "HEALTHCHECK")
    assert len(checks) == 1, checks
    options, _, command = checks[0].partition("CMD")
    assert command, f"HEALTHCHECK {checks[0]} has no CMD"
    assert "--timeout=" in options and "--interval=" in options, options
    program = exec_form(command)[0]
    copied = [exec_form(c)[-1] for c in Dockerfile.values(final, "COPY")]
    assert program in copied, f"HEALTHCHECK runs {program}, which no COPY puts there ({copied})"
    assert any("docker/healthcheck.sh" in c for c in Dockerfile.values(final, "COPY"))


def test_dockerfile_serves_with_the_copied_sample_settings():
    final = dockerfile().final()
    copies = [c.split() for c in Dockerfile.values(final, "COPY")]
    settings_copy = [c for c in copies if "docker/graspd.toml" in c]
    assert len(settings_copy) == 1, copies
    target = settings_copy[0][-1]
    entrypoint = exec_form(Dockerfile.values(final, "ENTRYPOINT")[-1])
    cmd = exec_form(Dockerfile.values(final, "CMD")[-1])
    assert Path(entrypoint[0]).name == "graspd", entrypoint
    assert cmd[0] == "serve" and cmd[cmd.index("--config") + 1] == target, (cmd, target)


def test_every_file_the_dockerfile_copies_from_the_context_exists():
    for stage in dockerfile().stages:
        for copy in Dockerfile.values(stage, "COPY"):
            words = [w for w in copy.split() if not w.startswith("--")]
            if copy.startswith("--from=") or stage["name"] == "prebuilt":
                continue  # prebuilt/ is docker/ci.sh's context, not the repository's
            for source in words[:-1]:
                assert (REPO / source).exists(), f"COPY {source}: no such file in the context"


# ---------------------------------------------------------------------------------------------
# Ports and paths


def test_every_port_agrees_with_the_bind_port_of_graspd_toml():
    df = dockerfile()
    ports: dict[str, int] = {}
    exposed = Dockerfile.values(df.final(), "EXPOSE")
    assert len(exposed) == 1, exposed
    ports["Dockerfile EXPOSE"] = int(exposed[0].split("/")[0])
    ports["healthcheck.sh default"] = healthcheck_script_defaults()[0]
    graspd = compose()["services"]["graspd"]
    for value in graspd["expose"]:
        ports["compose graspd expose"] = int(str(value).split("/")[0])
    test = graspd["healthcheck"]["test"]
    ports["compose graspd healthcheck"] = int(test[2])
    server_ports = {
        int(words[3].rpartition(":")[2])
        for words in haproxy_section("backend", haproxy_backend_name())
        if words[0] == "server-template"
    }
    assert len(server_ports) == 1, server_ports
    ports["haproxy backend servers"] = server_ports.pop()
    container = deployment_container()
    for p in container["ports"]:
        ports[f"k8s containerPort {p.get('name')}"] = p["containerPort"]
    for probe in ("startupProbe", "readinessProbe", "livenessProbe"):
        ports[f"k8s {probe}"] = container_port(container[probe]["httpGet"]["port"])
    service = k8s_one("Service")
    for p in service["spec"]["ports"]:
        ports[f"k8s Service targetPort {p['name']}"] = container_port(p["targetPort"])
    annotations = k8s_one("Deployment")["spec"]["template"]["metadata"]["annotations"]
    ports["k8s prometheus.io/port"] = int(annotations["prometheus.io/port"])
    ports["k8s ConfigMap bind"] = bind_port(configmap_toml())
    wrong = {where: port for where, port in ports.items() if port != SERVICE_PORT}
    assert not wrong, f"graspd.toml binds {SERVICE_PORT}, but {wrong}"


def health_check_paths() -> dict[str, str]:
    paths = {"healthcheck.sh default": healthcheck_script_defaults()[1]}
    paths["compose graspd healthcheck"] = compose()["services"]["graspd"]["healthcheck"]["test"][3]
    httpchk = [d for d in haproxy_section("backend", haproxy_backend_name()) if d[:2] == ["option", "httpchk"]]
    assert len(httpchk) == 1 and httpchk[0][2] == "GET", httpchk
    paths["haproxy httpchk"] = httpchk[0][3]
    container = deployment_container()
    for probe in ("startupProbe", "readinessProbe", "livenessProbe"):
        paths[f"k8s {probe}"] = container[probe]["httpGet"]["path"]
    annotations = k8s_one("Deployment")["spec"]["template"]["metadata"]["annotations"]
    paths["k8s prometheus.io/path"] = annotations["prometheus.io/path"]
    return paths


def test_every_health_check_path_is_a_get_route_of_the_openapi_document():
    routes = openapi_get_paths()
    missing = {where: path for where, path in health_check_paths().items() if path not in routes}
    assert not missing, f"not GET routes of openapi/openapi.json ({sorted(routes)}): {missing}"


def test_readiness_checks_ask_readyz_and_liveness_checks_ask_healthz():
    paths = health_check_paths()
    # A load balancer must drop a replica that is shutting down: that is readiness, not liveness.
    assert paths["haproxy httpchk"] == "/readyz"
    assert paths["k8s readinessProbe"] == "/readyz"
    # Restarting a pod because it is busy or draining would be wrong: liveness is /healthz.
    assert paths["k8s livenessProbe"] == "/healthz"
    assert paths["k8s startupProbe"] == "/healthz"
    assert paths["healthcheck.sh default"] == "/healthz"


# ---------------------------------------------------------------------------------------------
# Compose


def test_compose_runs_three_graspd_replicas_built_from_the_dockerfile():
    graspd = compose()["services"]["graspd"]
    assert graspd["deploy"]["replicas"] == 3
    # podman-compose starts `replicas` only with the mode said (Docker defaults to it).
    assert graspd["deploy"].get("mode") == "replicated", graspd["deploy"]
    build = graspd["build"]
    context = (DOCKER / build["context"]).resolve()
    assert context == REPO, f"build context {context} is not the repository root"
    assert (context / build["dockerfile"]).resolve() == DOCKER / "Dockerfile"
    # Compose builds the binary in the image, never a prebuilt one from outside.
    assert build.get("args", {}).get("GRASPD_BINARY") == "build", build
    limits = graspd["deploy"]["resources"]["limits"]
    assert "cpus" in limits and "memory" in limits, limits


def test_compose_load_balancer_is_haproxy_with_the_repository_config_mounted():
    services = compose()["services"]
    assert set(services) == {"graspd", "lb"}, set(services)
    lb = services["lb"]
    assert lb["image"].split(":")[0] == "haproxy", lb["image"]
    mounts = [v.split(":") for v in lb["volumes"]]
    assert ["./haproxy.cfg", "/usr/local/etc/haproxy/haproxy.cfg", "ro"] in mounts, mounts
    assert (DOCKER / "haproxy.cfg").is_file()
    assert lb["depends_on"]["graspd"]["condition"] == "service_healthy"


def test_compose_graspd_is_reached_only_through_the_load_balancer():
    services = compose()["services"]
    assert "ports" not in services["graspd"], "graspd replicas publish ports: they would clash"
    binds = [d for d in haproxy_section("frontend") if d[0] == "bind"]
    assert len(binds) == 1, binds
    frontend_port = int(binds[0][1].rpartition(":")[2])
    published = [str(p).rsplit(":", 1)[-1] for p in services["lb"]["ports"]]
    assert str(frontend_port) in published, f"HAProxy listens on {frontend_port}, lb publishes {published}"


def test_compose_graspd_takes_its_settings_from_graspd_toml_and_its_keys_from_the_environment():
    graspd = compose()["services"]["graspd"]
    command = graspd["command"]
    config = command[command.index("--config") + 1]
    mounts = [v.split(":") for v in graspd["volumes"]]
    assert ["./graspd.toml", config, "ro"] in mounts, (mounts, config)
    keys = graspd["environment"]["GRASPD_API_KEYS"]
    # Required interpolation: compose refuses to start without keys instead of using the samples.
    assert re.fullmatch(r"\$\{GRASPD_API_KEYS:\?.+\}", keys), keys
    env_names = set(graspd["environment"])
    assert env_names <= {f"GRASPD_{k.upper()}" for k in server_setting_keys()}, env_names


def test_compose_stop_grace_exceeds_the_server_shutdown_delay_and_grace():
    graspd = compose()["services"]["graspd"]
    grace = duration_seconds(graspd["stop_grace_period"])
    delay_ms = int(graspd["environment"].get("GRASPD_SHUTDOWN_DELAY_MS", settings().get("shutdown_delay_ms", 0)))
    assert delay_ms > 0, "a replica stops accepting only after HAProxy has taken it out"
    assert grace > (delay_ms + settings()["shutdown_grace_ms"]) / 1000, (grace, delay_ms)


# ---------------------------------------------------------------------------------------------
# HAProxy


def test_haproxy_balances_by_least_connections_with_active_readiness_checks():
    backend = haproxy_section("backend", haproxy_backend_name())
    assert ["balance", "leastconn"] in backend
    assert ["option", "httpchk", "GET", "/readyz"] in backend
    assert ["http-check", "expect", "status", "200"] in backend
    defaults = [d for d in backend if d[0] == "default-server"]
    templates = [d for d in backend if d[0] == "server-template"]
    assert templates, "no server-template"
    checked = all("check" in d for d in defaults + templates) or any("check" in d for d in defaults)
    assert checked, "servers are not health-checked (`check`)"


def test_haproxy_backend_slots_match_the_compose_replicas_and_service_name():
    templates = [d for d in haproxy_section("backend", haproxy_backend_name()) if d[0] == "server-template"]
    assert len(templates) == 1, templates
    _, _, count, address = templates[0][:4]
    host = address.rpartition(":")[0]
    assert host in compose()["services"], f"HAProxy resolves {host}, not a compose service"
    assert int(count) == compose()["services"][host]["deploy"]["replicas"]
    defaults = [d for d in haproxy_section("backend", haproxy_backend_name()) if d[0] == "default-server"]
    resolvers = [d[d.index("resolvers") + 1] for d in defaults if "resolvers" in d]
    assert resolvers and all(haproxy_section("resolvers", r) for r in resolvers), resolvers


def test_haproxy_reads_its_nameserver_from_resolv_conf_on_any_container_network():
    # Docker's embedded DNS is 127.0.0.11, Podman's aardvark-dns the network's gateway: a fixed
    # nameserver works on one of them only (under Podman every slot stayed MAINT (resolution)).
    for _, name, directives in [s for s in haproxy_sections() if s[0] == "resolvers"]:
        assert ["parse-resolv-conf"] in directives, f"resolvers {name}: no parse-resolv-conf"
        assert not [d for d in directives if d[0] == "nameserver"], f"resolvers {name}: a fixed nameserver"


def test_haproxy_resends_only_what_no_replica_answered_and_says_when_to_retry():
    defaults = haproxy_section("defaults")
    assert ["retry-on", "conn-failure", "empty-response"] in defaults, defaults
    assert ["retries", "1"] in defaults and ["option", "redispatch"] in defaults
    assert ["option", "http-server-close"] in defaults
    frontend = [d for k, _, d in haproxy_sections() if k == "frontend"][0]
    errors = {d[2]: d for d in frontend if d[:2] == ["http-error", "status"]}
    for status in ("502", "503"):
        assert status in errors and "Retry-After" in errors[status], f"http-error {status}: {errors.get(status)}"
    assert ["http-after-response", "set-status", "503", "if", "{", "status", "502", "}"] in frontend


def test_haproxy_timeouts_outlast_the_longest_request_graspd_allows():
    s = settings()
    # The answer can take a queue wait and then a whole plan.
    longest_s = (s["queue_timeout_ms"] + s["request_timeout_ms"]) / 1000
    assert haproxy_timeout("server") > longest_s
    # The body may take up to request_timeout_ms to arrive.
    assert haproxy_timeout("client") > s["request_timeout_ms"] / 1000


def haproxy_binary() -> str:
    found = shutil.which("haproxy")
    if found is None:
        if REQUIRE_LIVE:
            pytest.fail("haproxy is not installed (docker/ci.sh installs it)")
        pytest.skip("haproxy is not installed")
    return found


def test_haproxy_accepts_the_config():
    result = subprocess.run(
        [haproxy_binary(), "-c", "-f", str(DOCKER / "haproxy.cfg")], capture_output=True, text=True
    )
    assert result.returncode == 0, result.stdout + result.stderr


# ---------------------------------------------------------------------------------------------
# Kubernetes


def test_kubernetes_manifests_have_each_required_kind_with_its_api_version():
    kinds = {(doc["kind"], doc["apiVersion"]) for _, doc in k8s_documents()}
    for needed in [
        ("Deployment", "apps/v1"),
        ("Service", "v1"),
        ("HorizontalPodAutoscaler", "autoscaling/v2"),
        ("PodDisruptionBudget", "policy/v1"),
        ("ConfigMap", "v1"),
        ("Secret", "v1"),
    ]:
        assert needed in kinds, f"no {needed[0]} ({needed[1]}) in docker/k8s"


def test_kustomization_lists_every_manifest_but_the_example_secret():
    kustomization = yaml.safe_load((K8S / "kustomization.yaml").read_text(encoding="utf-8"))
    listed = set(kustomization["resources"])
    manifests = {p.name for p in K8S.glob("*.yaml")} - {"kustomization.yaml"}
    assert listed == manifests - {"secret.example.yaml"}, (listed, manifests)


def test_deployment_has_readiness_liveness_probes_and_resource_requests_and_limits():
    container = deployment_container()
    for probe in ("readinessProbe", "livenessProbe"):
        assert "httpGet" in container[probe], probe
        assert container[probe].get("periodSeconds", 10) > 0
        assert container[probe].get("timeoutSeconds", 1) >= 1
    resources = container["resources"]
    for kind in ("requests", "limits"):
        assert {"cpu", "memory"} <= set(resources[kind]), f"resources.{kind}: {resources[kind]}"
    assert float(str(resources["requests"]["cpu"]).rstrip("m")) > 0
    # A liveness probe that gives up faster than readiness would restart draining pods.
    live, ready = container["livenessProbe"], container["readinessProbe"]
    live_s = live["periodSeconds"] * live["failureThreshold"]
    ready_s = ready["periodSeconds"] * ready["failureThreshold"]
    assert live_s >= ready_s, (live_s, ready_s)


def test_deployment_runs_as_the_dockerfile_user_without_privileges():
    uid = int(Dockerfile.values(dockerfile().final(), "USER")[-1].partition(":")[0])
    pod = k8s_one("Deployment")["spec"]["template"]["spec"]
    assert pod["securityContext"]["runAsNonRoot"] is True
    assert pod["securityContext"]["runAsUser"] == uid, (pod["securityContext"], uid)
    container = deployment_container()["securityContext"]
    assert container["allowPrivilegeEscalation"] is False
    assert container["readOnlyRootFilesystem"] is True
    assert container["capabilities"]["drop"] == ["ALL"]


def test_deployment_mounts_the_configmap_where_its_config_flag_points():
    container = deployment_container()
    args = container["args"]
    config = Path(args[args.index("--config") + 1])
    pod = k8s_one("Deployment")["spec"]["template"]["spec"]
    volumes = {v["name"]: v for v in pod["volumes"]}
    mounts = [m for m in container["volumeMounts"] if Path(m["mountPath"]) == config.parent]
    assert len(mounts) == 1, f"nothing mounted at {config.parent}"
    volume = volumes[mounts[0]["name"]]
    assert volume["configMap"]["name"] == k8s_one("ConfigMap")["metadata"]["name"]
    assert config.name in k8s_one("ConfigMap")["data"], config.name
    # And it is the path the image's own CMD uses, so the ConfigMap replaces the baked-in sample.
    cmd = exec_form(Dockerfile.values(dockerfile().final(), "CMD")[-1])
    assert cmd == args, (cmd, args)


def test_configmap_settings_equal_graspd_toml():
    assert configmap_toml() == settings()


def test_settings_files_bake_in_no_keys_and_require_some():
    for where, values in [("docker/graspd.toml", settings()), ("ConfigMap", configmap_toml())]:
        assert "api_keys" not in values, f"{where}: keys baked into the image or the ConfigMap"
        assert values.get("require_api_keys") is True, f"{where}: would serve without keys"


def test_settings_files_use_only_keys_the_server_knows():
    known = server_setting_keys()
    for where, values in [("docker/graspd.toml", settings()), ("ConfigMap", configmap_toml())]:
        unknown = set(values) - known
        assert not unknown, f"{where}: keys the server refuses: {unknown}"


def test_deployment_reads_api_keys_from_the_secret_the_example_defines():
    env = {e["name"]: e for e in deployment_container()["env"]}
    ref = env["GRASPD_API_KEYS"]["valueFrom"]["secretKeyRef"]
    secret = example_secret()
    assert ref["name"] == secret["metadata"]["name"]
    assert ref["key"] in secret["stringData"]
    assert ref.get("optional", False) is False, "pods must not start without keys"
    assert set(env) <= {f"GRASPD_{k.upper()}" for k in server_setting_keys()}, set(env)


def test_sample_keys_are_placeholders_the_server_would_accept():
    samples: dict[str, list[str]] = {
        "secret.example.yaml": [
            pair.split(":", 1)[1] for pair in example_secret()["stringData"]["GRASPD_API_KEYS"].split(",")
        ],
    }
    env_example = (DOCKER / ".env.example").read_text(encoding="utf-8")
    value = re.search(r"^GRASPD_API_KEYS=(.+)$", env_example, re.M)
    assert value, ".env.example sets no GRASPD_API_KEYS"
    samples["docker/.env.example"] = [pair.split(":", 1)[1] for pair in value.group(1).split(",")]
    for where, keys in samples.items():
        assert keys, where
        for key in keys:
            assert key.startswith("replace-me"), f"{where}: {key!r} does not look like a placeholder"
            assert len(key) >= 16 and key.isascii() and key.isprintable() and " " not in key, key


def test_hpa_scales_the_deployment_by_name_on_cpu_utilisation():
    hpa = k8s_one("HorizontalPodAutoscaler")["spec"]
    deployment = k8s_one("Deployment")
    target = hpa["scaleTargetRef"]
    assert (target["apiVersion"], target["kind"], target["name"]) == (
        deployment["apiVersion"],
        "Deployment",
        deployment["metadata"]["name"],
    )
    cpu = [m for m in hpa["metrics"] if m["type"] == "Resource" and m["resource"]["name"] == "cpu"]
    assert len(cpu) == 1 and cpu[0]["resource"]["target"]["type"] == "Utilization"
    assert 0 < cpu[0]["resource"]["target"]["averageUtilization"] <= 100
    assert hpa["minReplicas"] <= deployment["spec"]["replicas"] <= hpa["maxReplicas"]
    # Utilization is relative to the request: without one the HPA cannot act.
    assert "cpu" in deployment_container()["resources"]["requests"]


def test_pdb_and_service_select_the_deployment_pods():
    deployment = k8s_one("Deployment")
    pod_labels = deployment["spec"]["template"]["metadata"]["labels"]
    selector = deployment["spec"]["selector"]["matchLabels"]
    assert selector.items() <= pod_labels.items(), "the Deployment does not select its own pods"
    pdb = k8s_one("PodDisruptionBudget")["spec"]["selector"]["matchLabels"]
    assert pdb and pdb.items() <= pod_labels.items(), (pdb, pod_labels)
    service = k8s_one("Service")["spec"]["selector"]
    assert service and service.items() <= pod_labels.items(), (service, pod_labels)


def test_pdb_leaves_room_for_a_drain_at_the_smallest_scale():
    pdb = k8s_one("PodDisruptionBudget")["spec"]
    min_replicas = k8s_one("HorizontalPodAutoscaler")["spec"]["minReplicas"]
    assert ("maxUnavailable" in pdb) != ("minAvailable" in pdb), "set exactly one of them"
    if "maxUnavailable" in pdb:
        assert 1 <= int(pdb["maxUnavailable"]) < min_replicas
    else:
        assert 1 <= int(pdb["minAvailable"]) < min_replicas


def test_service_target_port_is_the_container_port():
    ports = {p["containerPort"] for p in deployment_container()["ports"]}
    for p in k8s_one("Service")["spec"]["ports"]:
        assert container_port(p["targetPort"]) in ports, p


def test_termination_grace_covers_prestop_and_the_server_shutdown_grace():
    pod = k8s_one("Deployment")["spec"]["template"]["spec"]
    pre_stop = deployment_container()["lifecycle"]["preStop"]["exec"]["command"]
    assert pre_stop[0] == "sleep", pre_stop
    needed_s = float(pre_stop[1]) + settings()["shutdown_grace_ms"] / 1000
    assert pod["terminationGracePeriodSeconds"] > needed_s, (pod["terminationGracePeriodSeconds"], needed_s)


def test_kubernetes_manifests_validate_against_the_kubernetes_schemas():
    kubernetes_validate = pytest.importorskip("kubernetes_validate")
    version = kubernetes_validate.latest_version()
    for path, doc in k8s_documents():
        try:
            kubernetes_validate.validate(doc, version, strict=True)
        except kubernetes_validate.ValidationError as e:
            pytest.fail(f"{path.name} ({doc['kind']}) against Kubernetes {version}: {e.message} at {list(e.path)}")


def test_kustomize_renders_every_listed_manifest():
    kubectl = shutil.which("kubectl")
    if kubectl is None:
        pytest.skip("kubectl is not installed")
    result = subprocess.run([kubectl, "kustomize", str(K8S)], capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    kinds = sorted(d["kind"] for d in yaml.safe_load_all(result.stdout) if d)
    assert kinds == sorted(
        ["ConfigMap", "Deployment", "Service", "HorizontalPodAutoscaler", "PodDisruptionBudget"]
    ), kinds


# ---------------------------------------------------------------------------------------------
# Live: the real server, the health-check script and HAProxy


def graspd_binary() -> str:
    path = Path(os.environ.get("GRASPD_BIN", REPO / "target/release/graspd"))
    if not (path.is_file() and os.access(path, os.X_OK)):
        if REQUIRE_LIVE:
            pytest.fail(f"no graspd binary at {path} (cargo build --release --locked, or set GRASPD_BIN)")
        pytest.skip(f"no graspd binary at {path}")
    return str(path)


def server_environment(**extra: str) -> dict[str, str]:
    # The server refuses unknown GRASPD_* variables, and this process may carry client ones.
    env = {k: v for k, v in os.environ.items() if not k.startswith("GRASPD_")}
    env.update(extra)
    return env


class Server:
    """graspd serve on 127.0.0.1:0, its address read from its first log line."""

    def __init__(self, *args: str, env: dict[str, str] | None = None, port: int = 0):
        self.log = tempfile.TemporaryFile(mode="w+")
        self.process = subprocess.Popen(
            [graspd_binary(), "serve", *args, "--bind", f"127.0.0.1:{port}", "--log-format", "text"],
            stdout=self.log,
            stderr=self.log,
            env=env or server_environment(),
        )
        self.port = 0
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline and self.process.poll() is None:
            self.log.seek(0)
            match = re.search(r"listening on http://127\.0\.0\.1:(\d+)", self.log.read())
            if match:
                self.port = int(match.group(1))
                break
            time.sleep(0.05)
        if not self.port:
            self.stop()
            self.log.seek(0)
            pytest.fail(f"graspd did not start: {self.log.read()}")
        self.url = f"http://127.0.0.1:{self.port}"

    def stop(self) -> None:
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGTERM)
            try:
                self.process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()


def http(url: str, body: bytes | None = None, headers: dict[str, str] | None = None) -> tuple[int, bytes]:
    request = urllib.request.Request(url, data=body, headers=headers or {})
    try:
        with urllib.request.urlopen(request, timeout=30) as response:
            return response.status, response.read()
    except urllib.error.HTTPError as e:
        return e.code, e.read()


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


ANALYZE_BODY = json.dumps(
    {
        "contacts": [
            {"point": [-1, 0], "inward_normal": [1, 0]},
            {"point": [1, 0], "inward_normal": [-1, 0]},
            {"point": [0, 1], "inward_normal": [0, -1]},
        ],
        "mu": 0.5,
        "com": [0, 0],
        "rho": 1,
    }
).encode()


def test_healthcheck_script_finds_a_live_server_healthy_and_a_closed_port_unhealthy():
    server = Server()
    try:
        script = str(DOCKER / "healthcheck.sh")
        env = server_environment()
        ok = subprocess.run(["bash", script, str(server.port)], env=env, capture_output=True, timeout=10)
        assert ok.returncode == 0, ok.stderr
        ready = subprocess.run(["bash", script, str(server.port), "/readyz"], env=env, capture_output=True, timeout=10)
        assert ready.returncode == 0, ready.stderr
        # The port of GRASPD_BIND stands in for the default, as in a container started with it.
        bound = subprocess.run(
            ["bash", script], env={**env, "GRASPD_BIND": f"0.0.0.0:{server.port}"}, capture_output=True, timeout=10
        )
        assert bound.returncode == 0, bound.stderr
        missing = subprocess.run(["bash", script, str(server.port), "/nope"], env=env, capture_output=True, timeout=10)
        assert missing.returncode == 1 and b"404" in missing.stderr, missing.stderr
    finally:
        server.stop()
    closed = subprocess.run(["bash", script, str(server.port)], env=env, capture_output=True, timeout=10)
    assert closed.returncode == 1, closed.stderr
    # One line of its own, not bash's "connect: Connection refused" pair before it.
    assert closed.stderr.decode().splitlines() == [f"unhealthy: nothing listens on 127.0.0.1:{server.port}"], closed.stderr


def test_healthcheck_script_gives_up_before_the_engine_kills_it():
    text = (DOCKER / "healthcheck.sh").read_text(encoding="utf-8")
    waits = [int(n) for n in re.findall(r"read -r -t (\d+)", text)]
    assert waits, "healthcheck.sh: no `read -r -t N`"
    options = Dockerfile.values(dockerfile().final(), "HEALTHCHECK")[0]
    engine = {"Dockerfile": haproxy_seconds(re.search(r"--timeout=(\w+)", options).group(1))}
    engine["compose"] = duration_seconds(compose()["services"]["graspd"]["healthcheck"]["timeout"])
    for where, seconds in engine.items():
        assert max(waits) < seconds, f"the script waits {max(waits)} s, {where} kills it at {seconds} s"


@pytest.mark.parametrize("source", ["docker/graspd.toml", "ConfigMap graspd-config"])
def test_the_server_starts_with_each_settings_file_and_enforces_its_keys(source, tmp_path):
    if source == "docker/graspd.toml":
        path = DOCKER / "graspd.toml"
    else:
        path = tmp_path / "graspd.toml"
        path.write_text(k8s_one("ConfigMap")["data"]["graspd.toml"], encoding="utf-8")
    key = "deploy-test-" + os.urandom(8).hex()
    env = server_environment(GRASPD_API_KEYS=f"cell-a:{key}")
    server = Server("--config", str(path), env=env)
    try:
        assert http(server.url + "/readyz")[0] == 200
        headers = {"Content-Type": "application/json"}
        assert http(server.url + "/v1/analyze", ANALYZE_BODY, headers)[0] == 401
        status, body = http(server.url + "/v1/analyze", ANALYZE_BODY, {**headers, "Authorization": f"Bearer {key}"})
        assert status == 200 and json.loads(body)["force_closure"] is True, body
    finally:
        server.stop()
    assert server.process.returncode == 0, "graspd did not exit 0 on SIGTERM"


@pytest.mark.parametrize("keys", [None, ""])
def test_the_image_settings_refuse_to_start_without_keys(keys, tmp_path):
    # What `docker run graspd` without -e GRASPD_API_KEYS (or with an empty one) would do.
    extra = {} if keys is None else {"GRASPD_API_KEYS": keys}
    done = subprocess.run(
        [graspd_binary(), "serve", "--config", str(DOCKER / "graspd.toml"), "--bind", "127.0.0.1:0"],
        env=server_environment(**extra),
        capture_output=True,
        timeout=10,
    )
    assert done.returncode != 0, done
    message = done.stderr.decode().strip()
    assert len(message.splitlines()) == 1 and "require_api_keys" in message and "GRASPD_API_KEYS" in message, message
    assert b"listening" not in done.stdout + done.stderr


def haproxy_config_for(backends: list[int], front_port: int, stats_port: int) -> str:
    """The committed config with its Docker-only parts swapped for loopback: the frontend and stats
    ports, and the server-template's DNS slots replaced by one server per local graspd."""
    out = []
    section = ""
    for raw in (DOCKER / "haproxy.cfg").read_text(encoding="utf-8").splitlines():
        words = raw.split("#", 1)[0].split()
        if raw and not raw[0].isspace() and words:
            section = words[0]
        if section in ("frontend", "listen") and words[:1] == ["bind"]:
            port = front_port if section == "frontend" else stats_port
            out.append(f"    bind 127.0.0.1:{port}")
        elif words[:1] == ["server-template"]:
            prefix, count = words[1], int(words[2])
            assert count == len(backends), (count, backends)
            out += [f"    server {prefix}{i + 1} 127.0.0.1:{port}" for i, port in enumerate(backends)]
        elif words[:1] == ["default-server"]:
            kept, skip = [], 0
            for word in words:
                if skip:
                    skip -= 1
                elif word in ("resolvers", "init-addr"):
                    skip = 1
                else:
                    kept.append(word)
            out.append("    " + " ".join(kept))
        else:
            out.append(raw)
    return "\n".join(out) + "\n"


def haproxy_states(stats_url: str) -> dict[str, str]:
    status, body = http(stats_url + "/;csv")
    assert status == 200, body
    lines = body.decode().lstrip("# ").splitlines()
    header = lines[0].split(",")
    rows = [dict(zip(header, line.split(","))) for line in lines[1:] if line]
    backend = haproxy_backend_name()
    return {r["svname"]: r["status"] for r in rows if r["pxname"] == backend and r["svname"] != "BACKEND"}


def start_haproxy(tmp_path: Path, backends: list[int]) -> tuple[subprocess.Popen, object, str, str]:
    """HAProxy with the committed config in front of `backends` (loopback ports), logging to
    tmp_path/haproxy.log: the process, its log, the front URL and the stats URL. Not yet waited
    for (`wait_for_haproxy`); stopped by `stop_haproxy`."""
    front, stats = free_port(), free_port()
    config = tmp_path / "haproxy.cfg"
    config.write_text(haproxy_config_for(backends, front, stats), encoding="utf-8")
    log = open(tmp_path / "haproxy.log", "w+")
    lb = subprocess.Popen([haproxy_binary(), "-db", "-f", str(config)], stdout=log, stderr=log)
    return lb, log, f"http://127.0.0.1:{front}", f"http://127.0.0.1:{stats}"


def stop_haproxy(lb: subprocess.Popen, log) -> None:
    """SIGTERM, then SIGKILL after 10 s; the log closed."""
    lb.send_signal(signal.SIGTERM)
    try:
        lb.wait(timeout=10)
    except subprocess.TimeoutExpired:
        lb.kill()
        lb.wait()
    log.close()


def wait_for_haproxy(stats_url: str, lb: subprocess.Popen, log) -> None:
    """Until HAProxy's stats page answers (10 s at most), failing with its log if it exits."""
    deadline = time.monotonic() + 10
    while True:
        try:
            haproxy_states(stats_url)
            return
        except (urllib.error.URLError, ConnectionError):
            if time.monotonic() > deadline or lb.poll() is not None:
                log.seek(0)
                pytest.fail(f"HAProxy did not start: {log.read()}")
            time.sleep(0.1)


def wait_for_states(stats_url: str, want: dict[str, str], seconds: float) -> dict[str, str]:
    deadline = time.monotonic() + seconds
    states = {}
    while time.monotonic() < deadline:
        states = haproxy_states(stats_url)
        # Exact states: "UP 1/2" is a replica on its way down, "DOWN 1/2" one on its way up.
        if all(states.get(name) == state for name, state in want.items()):
            return states
        time.sleep(0.2)
    pytest.fail(f"HAProxy states {states}, waited {seconds} s for {want}")


def analyze_count(url: str) -> int:
    status, body = http(url + "/metrics")
    assert status == 200
    found = re.findall(r'^graspd_http_requests_total\{route="/v1/analyze".*status="200".*\} (\d+)', body.decode(), re.M)
    return sum(int(n) for n in found)


def test_haproxy_spreads_requests_over_three_replicas_and_routes_around_a_stopped_one(tmp_path):
    haproxy_binary()  # skips (or fails under CI) before any server starts
    servers = [Server() for _ in range(3)]
    lb, log, lb_url, stats_url = start_haproxy(tmp_path, [s.port for s in servers])
    try:
        wait_for_haproxy(stats_url, lb, log)
        names = [f"graspd{i}" for i in (1, 2, 3)]
        wait_for_states(stats_url, {n: "UP" for n in names}, 15)

        headers = {"Content-Type": "application/json"}
        for _ in range(30):
            status, body = http(lb_url + "/v1/analyze", ANALYZE_BODY, headers)
            assert status == 200, body
        counts = [analyze_count(s.url) for s in servers]
        assert sum(counts) == 30 and min(counts) >= 5, f"requests per replica {counts}"

        # The curl scripts pass through the load balancer as they do against one server.
        run_all = subprocess.run(
            ["bash", str(REPO / "clients/curl/run-all.sh"), lb_url],
            capture_output=True, text=True, timeout=300, env=server_environment(),
        )
        assert run_all.returncode == 0, run_all.stdout + run_all.stderr

        # A replica stops: requests keep succeeding (retried on another replica until the health
        # check takes it out), and the check marks it DOWN.
        servers[0].stop()
        for _ in range(20):
            status, body = http(lb_url + "/v1/analyze", ANALYZE_BODY, headers)
            assert status == 200, body
        wait_for_states(stats_url, {"graspd1": "DOWN", "graspd2": "UP", "graspd3": "UP"}, 15)
        for _ in range(10):
            assert http(lb_url + "/v1/analyze", ANALYZE_BODY, headers)[0] == 200
    finally:
        stop_haproxy(lb, log)
        for s in servers:
            s.stop()


# ---------------------------------------------------------------------------------------------
# Failover under load: three replicas behind the committed HAProxy config, one stopped with SIGTERM
# and another killed with SIGKILL (then restarted) while two kinds of clients send requests.

def ring_contacts(n: int) -> list[dict]:
    """n contacts around the unit circle, pushing inward: a closed grasp whose analysis takes
    long enough (24 contacts: the wrench hull over C(48, 3) triples, tens of ms) to be in flight
    when a replica dies."""
    import math

    angles = [2 * math.pi * i / n for i in range(n)]
    return [{"point": [math.cos(a), math.sin(a)], "inward_normal": [-math.cos(a), -math.sin(a)]} for a in angles]


SLOW_BODY = json.dumps({"contacts": ring_contacts(24), "mu": 0.5, "com": [0, 0], "rho": 1}).encode()
# The client threads' plan: a 100-gon of 1000 x 1000 px with fine fitting, about 70,000 triplets
# (a fifth of a second idle, more under the load), so the replica killed while it runs is killed
# with it in flight, not a moment after it answered. Stored, not deflated, the PNG is 1 MB: far
# over HAProxy's 16 kB buffer, so HAProxy cannot resend it and the retry is left to the client.
PLAN_POLYGON = (100, 1000)
PLAN_PARAMS = {"merge_angle_deg": 1, "fit_tolerance_px": 1, "max_valid": 0, "max_rejected": 0}

# (kind, method, path, body, the status the server answers it with)
LOAD_REQUESTS = [
    ("slow_valid", "POST", "/v1/analyze", SLOW_BODY, 200),
    ("valid", "POST", "/v1/analyze", ANALYZE_BODY, 200),
    ("malformed_json", "POST", "/v1/analyze", b'{"contacts": [', 400),
    ("valid", "POST", "/v1/analyze", ANALYZE_BODY, 200),
    ("invalid_contacts", "POST", "/v1/analyze", json.dumps({"contacts": [], "mu": 0.5, "com": [0, 0]}).encode(), 422),
    ("valid", "POST", "/v1/analyze", ANALYZE_BODY, 200),
    ("not_found", "GET", "/v1/nope", None, 404),
]
LOAD_MAX_REQUESTS = 40000
LOAD_MAX_SECONDS = 60.0


class Load:
    """Loopback load on the load balancer, bounded in count and time, recorded by phase.

    `raw` threads send LOAD_REQUESTS (small JSON bodies, which HAProxy can resend) and record what
    came back: a status, or the connection error (then they reconnect); nothing is retried.
    `client` threads send plans of a 1 MB image (too big for HAProxy to resend) and valid and
    invalid analyses through clients/python's Client with its retries; what its transport saw
    (503s, connection errors) is counted apart from what the calls returned."""

    def __init__(self, url: str, raw_threads: int, client_threads: int):
        import graspd_client  # clients/python, from the repository (see python_client_path)

        self.host, self.port = url.removeprefix("http://").split(":")
        self.url = url
        self.phase = "before"
        self.lock = threading.Lock()
        self.raw: list[tuple[str, str, str, bool]] = []  # (phase, kind, outcome, as expected)
        self.client: list[tuple[str, str, str, bool]] = []
        self.client_saw: Counter[tuple[str, str]] = Counter()
        self.stop_at = time.monotonic() + LOAD_MAX_SECONDS
        self.stopping = threading.Event()
        self.graspd_client = graspd_client
        self.threads = [threading.Thread(target=self.raw_worker, args=(i,)) for i in range(raw_threads)]
        self.threads += [threading.Thread(target=self.client_worker, args=(i,)) for i in range(client_threads)]

    def start(self) -> None:
        for thread in self.threads:
            thread.start()

    def done(self) -> bool:
        return (
            self.stopping.is_set()
            or time.monotonic() > self.stop_at
            or len(self.raw) + len(self.client) >= LOAD_MAX_REQUESTS
        )

    def finish(self) -> None:
        self.stopping.set()
        for thread in self.threads:
            thread.join(timeout=60)
        assert not any(t.is_alive() for t in self.threads), "a load thread hung"

    def raw_worker(self, index: int) -> None:
        """Even threads keep their connection to the load balancer alive, odd ones open one per
        request (`Connection: close`): a keep-alive connection the balancer closes as a request
        is sent on it (the race every HTTP client meets, and retries when it can) is then told
        apart from a request the balancer or a replica lost."""
        import http.client

        keep_alive = index % 2 == 0
        conn = None
        served = 0  # requests answered on the current connection
        i = index
        while not self.done():
            kind, method, path, body, expected = LOAD_REQUESTS[i % len(LOAD_REQUESTS)]
            i += 1
            try:
                if conn is None:
                    conn = http.client.HTTPConnection(self.host, int(self.port), timeout=30)
                    served = 0
                headers = {"Content-Type": "application/json"} if body is not None else {}
                if not keep_alive:
                    headers["Connection"] = "close"
                conn.request(method, path, body=body, headers=headers)
                response = conn.getresponse()
                response.read()
                served += 1
                outcome = str(response.status)
                if response.status == 503:
                    outcome += " retry-after=" + str(response.getheader("Retry-After"))
                ok = response.status == expected
                if not keep_alive or response.getheader("Connection", "").lower() == "close":
                    conn.close()
                    conn = None
            except (OSError, http.client.HTTPException) as e:
                reused = " on a reused keep-alive connection" if served else ""
                outcome, ok = f"connection error ({type(e).__name__}){reused}", False
                if conn is not None:
                    conn.close()
                conn = None
            with self.lock:  # the phase the answer (or the failure) came in
                self.raw.append((self.phase, kind, outcome, ok))
        if conn is not None:
            conn.close()

    def client_worker(self, index: int) -> None:
        import httpx

        errors = self.graspd_client.errors
        load = self

        class Counting(httpx.HTTPTransport):
            def handle_request(self, request: httpx.Request) -> httpx.Response:
                try:
                    response = super().handle_request(request)
                except httpx.TransportError as e:
                    with load.lock:
                        load.client_saw[(load.phase, f"connection error ({type(e).__name__})")] += 1
                    raise
                if response.status_code >= 500:
                    with load.lock:
                        load.client_saw[(load.phase, f"{response.status_code} retry-after={response.headers.get('retry-after')}")] += 1
                return response

        contacts = json.loads(ANALYZE_BODY)["contacts"]
        from imaging import regular_polygon_png  # clients/python/tests (see python_client_path)

        image = regular_polygon_png(*PLAN_POLYGON, level=0)
        client = self.graspd_client.Client(
            self.url, retries=3, backoff=0.1, max_retry_wait=2.0, timeout=30, transport=Counting()
        )
        i = index
        with client:
            while not self.done():
                valid = i % 4 != 3
                slow = valid and i % 2 == 1
                i += 1
                kind = ("plan_1MB" if slow else "valid") if valid else "invalid_contacts"
                try:
                    if slow:
                        plan = client.plan(image, params=PLAN_PARAMS)
                        outcome, ok = "200", plan is not None
                    elif valid:
                        result = client.analyze(contacts, mu=0.5, com=[0, 0], rho=1)
                        outcome, ok = ("200", True) if result.force_closure else ("wrong answer", False)
                    else:
                        client.analyze([], mu=0.5, com=[0, 0], rho=1)
                        outcome, ok = "200 (expected 422)", False
                except errors.UnprocessableEntityError:
                    outcome, ok = "422", not valid
                except errors.GraspdError as e:
                    outcome, ok = f"{type(e).__name__}: {e}", False
                with self.lock:
                    self.client.append((self.phase, kind, outcome, ok))

    @staticmethod
    def table(records: list[tuple[str, str, str, bool]], phases: list[str]) -> dict[str, dict]:
        out = {}
        for phase in phases:
            rows = [r for r in records if r[0] == phase]
            out[phase] = {
                "sent": len(rows),
                "answered": dict(sorted(Counter(r[2] for r in rows if not r[2].startswith("connection")).items())),
                "failed": len([r for r in rows if not r[3]]),
                "failures": dict(Counter(f"{r[1]}: {r[2]}" for r in rows if not r[3])),
            }
        return out


def python_client_path() -> None:
    """clients/python's package and its tests' picture helpers importable from the repository
    (httpx from requirements.txt)."""
    import sys

    for folder in ("clients/python/src", "clients/python/tests"):
        path = str(REPO / folder)
        if path not in sys.path:
            sys.path.insert(0, path)


def test_haproxy_failover_under_load_sigterm_drains_and_sigkill_fails_only_what_was_in_flight(tmp_path):
    python_client_path()
    haproxy_binary()
    servers = [Server() for _ in range(3)]
    ports = [s.port for s in servers]
    lb, log, lb_url, stats_url = start_haproxy(tmp_path, ports)
    load = None
    phases = ["before", "sigterm", "sigkill", "after"]
    marks: dict[str, float] = {}
    try:
        wait_for_haproxy(stats_url, lb, log)
        wait_for_states(stats_url, {f"graspd{i}": "UP" for i in (1, 2, 3)}, 15)

        load = Load(lb_url, raw_threads=6, client_threads=3)
        started = time.monotonic()
        load.start()
        time.sleep(2)

        # SIGTERM: graspd1 stops accepting and drains; HAProxy's next connection to it is refused
        # and redispatched, the health check takes it out.
        load.phase = "sigterm"
        marks["sigterm"] = time.monotonic() - started
        stopper = threading.Thread(target=servers[0].stop)
        stopper.start()
        wait_for_states(stats_url, {"graspd1": "DOWN"}, 15)
        stopper.join(timeout=15)
        assert servers[0].process.returncode == 0, "graspd1 did not exit 0 on SIGTERM"
        time.sleep(1)

        # SIGKILL: graspd2 dies with whatever it was answering; restarted on its port, it comes back.
        load.phase = "sigkill"
        marks["sigkill"] = time.monotonic() - started
        # Killed with a plan in flight (a client thread's, too big for HAProxy to resend).
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline:
            if json.loads(http(servers[1].url + "/healthz")[1])["plans_running"] > 0:
                break
            time.sleep(0.002)
        else:
            pytest.fail("no plan ran on graspd2 within 10 s")
        servers[1].process.kill()
        servers[1].process.wait()
        wait_for_states(stats_url, {"graspd2": "DOWN"}, 15)
        servers[1] = Server(port=ports[1])
        wait_for_states(stats_url, {"graspd2": "UP"}, 15)
        load.phase = "after"
        marks["after"] = time.monotonic() - started
        time.sleep(2)
        load.finish()
        marks["end"] = time.monotonic() - started

        raw = Load.table(load.raw, phases)
        client = Load.table(load.client, phases)
        print("\nfailover under load, seconds from the start of the load:", {k: round(v, 1) for k, v in marks.items()})
        for name, table in (("raw (no retries)", raw), ("clients/python Client (retries=3)", client)):
            print(f"{name}: sent {sum(t['sent'] for t in table.values())}")
            for phase, row in table.items():
                print(f"  {phase:8s} sent {row['sent']:6d}  failed {row['failed']:3d}  answered {row['answered']}"
                      + (f"  failures {row['failures']}" if row["failures"] else ""))
        print("what the Python client's transport saw (then retried):", dict(load.client_saw))
        (tmp_path / "failover.json").write_text(json.dumps({"marks": marks, "raw": raw, "client": client}, indent=1))

        assert all(raw[p]["sent"] >= 20 for p in phases), raw
        assert raw["before"]["failed"] == 0 and raw["after"]["failed"] == 0, raw
        # SIGTERM: nothing is lost. The only failures allowed are keep-alive connections the balancer
        # closed just as a request was sent on them (a clean close before any answer, which HTTP
        # clients retry); requests on fresh connections all succeed.
        drained = [r for r in load.raw if r[0] == "sigterm" and not r[3]]
        assert all(r[2].endswith("on a reused keep-alive connection") for r in drained), drained
        assert len(drained) <= 3, drained
        # SIGKILL: only what was in flight on graspd2 fails (at most one request per raw thread), and
        # each failure is the load balancer's clean 503 with Retry-After or a connection closed
        # without an answer.
        killed = [r for r in load.raw if r[0] == "sigkill" and not r[3]]
        assert len(killed) <= 6, killed
        assert all(r[2] == "503 retry-after=1" or r[2].startswith("connection error") for r in killed), killed
        # The Python client turns those into successes: not one of its calls failed, though its
        # transport saw the plan in flight on graspd2 fail (a connection closed or a 503).
        assert all(row["failed"] == 0 for row in client.values()), client
        assert sum(n for (phase, _), n in load.client_saw.items() if phase == "sigkill") >= 1, load.client_saw
        assert sum(row["sent"] for row in client.values()) >= 30, client
    finally:
        if load is not None:
            load.stopping.set()
            for thread in load.threads:
                thread.join(timeout=60)
        stop_haproxy(lb, log)
        for s in servers:
            s.stop()


def test_haproxy_answers_503_with_retry_after_when_no_replica_answers(tmp_path):
    """Replicas that take a request and close without a byte of answer (as one killed mid-request
    does): HAProxy resends once, then answers 503 `replica_lost` with Retry-After; once its checks
    take them all out, 503 `no_replica`, also with Retry-After (what clients/python retries)."""
    haproxy_binary()
    closers = []
    for _ in range(3):
        s = socket.socket()
        s.bind(("127.0.0.1", 0))
        s.listen(16)
        closers.append(s)
    stop = threading.Event()

    def close_everything(listener: socket.socket) -> None:
        listener.settimeout(0.1)
        while not stop.is_set():
            try:
                conn, _ = listener.accept()
            except OSError:
                continue
            conn.settimeout(1)
            try:
                conn.recv(65536)
            except OSError:
                pass
            conn.close()

    threads = [threading.Thread(target=close_everything, args=(s,)) for s in closers]
    for thread in threads:
        thread.start()
    lb, log, lb_url, stats_url = start_haproxy(tmp_path, [s.getsockname()[1] for s in closers])
    try:
        wait_for_haproxy(stats_url, lb, log)
        headers = {"Content-Type": "application/json"}

        def answer() -> tuple[int, str | None, dict]:
            request = urllib.request.Request(lb_url + "/v1/analyze", data=ANALYZE_BODY, headers=headers)
            try:
                with urllib.request.urlopen(request, timeout=30) as response:
                    return response.status, response.headers.get("Retry-After"), {}
            except urllib.error.HTTPError as e:
                return e.code, e.headers.get("Retry-After"), json.loads(e.read())

        status, retry_after, problem = answer()
        assert (status, retry_after, problem.get("code")) == (503, "1", "replica_lost"), (status, retry_after, problem)
        wait_for_states(stats_url, {f"graspd{i}": "DOWN" for i in (1, 2, 3)}, 15)
        status, retry_after, problem = answer()
        assert (status, retry_after, problem.get("code")) == (503, "1", "no_replica"), (status, retry_after, problem)
    finally:
        stop.set()
        stop_haproxy(lb, log)
        for thread in threads:
            thread.join(timeout=5)
        for s in closers:
            s.close()
