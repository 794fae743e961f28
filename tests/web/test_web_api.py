"""The web API (issue 20): a jump's round trip, the cache, every bad input answered with 422, no file
but by id and format name, the server answering while jumps are made; and the pieces behind it
(the cache, the jobs, the page's data) on their own."""
from __future__ import annotations

import asyncio
import io
import json
import threading
import time
import zipfile

import numpy as np
import pygltflib
import pytest
from scipy.spatial.transform import Rotation

from jumpsim.export.gltf import MJ_TO_GLTF, Rig
from jumpsim.export.motion import Motion
from jumpsim.export.render import muscle_lines
from jumpsim.export.tables import TABLES
from jumpsim.web.cache import JumpCache, cache_key, is_id
from jumpsim.web.jobs import AFFINITY_SLACK, Busy, JobTimeout, Workers, once
from jumpsim.web.series import muscle_anchors

FORMATS = ("glb", "bvh", "mot", "csv", "json", "mp4")


def _glb(data: bytes) -> pygltflib.GLTF2:
    return pygltflib.GLTF2.load_from_bytes(data)


# ---- a jump's round trip ----------------------------------------------------------------------------

def test_a_jump_comes_back_with_its_id_metrics_and_a_link_per_format(default_jump):
    j = default_jump
    assert is_id(j["id"]) and j["squat_percent"] == 100.0 and j["height_percent"] == 80.0
    assert set(j["files"]) == set(FORMATS)
    assert all(link == f"/api/jumps/{j['id']}/{fmt}" for fmt, link in j["files"].items())
    m = j["metrics"]
    assert m["took_off"] and m["squat_percent"] == 100.0 and m["height_percent"] == 80.0
    assert m["target_flight_height_m"] == pytest.approx(0.8 * m["max_flight_height_m"], rel=1e-12)
    assert abs(m["flight_height_m"] - m["target_flight_height_m"]) <= 0.001   # the generator's promise


def test_every_file_opens_as_what_it_claims_and_agrees_with_the_metrics(client, default_jump):
    files = {fmt: client.get(link) for fmt, link in default_jump["files"].items() if fmt != "mp4"}
    assert all(r.status_code == 200 for r in files.values())
    assert files["json"].json() == default_jump["metrics"]
    gltf = _glb(files["glb"].content)
    assert len(gltf.skins) == 1 and len(gltf.animations) == 1
    assert {"pelvis", "knee_l", "mtp_r", "arm_l"} <= {n.name for n in gltf.nodes}
    assert files["bvh"].text.startswith("HIERARCHY") and "MOTION" in files["bvh"].text
    with zipfile.ZipFile(io.BytesIO(files["mot"].content)) as z:
        assert {"coordinates.mot", "grf.mot", "grf_external_loads.xml"} <= set(z.namelist())
    with zipfile.ZipFile(io.BytesIO(files["csv"].content)) as z:
        assert sorted(z.namelist()) == sorted(f"{t}.csv" for t in TABLES)
        bcm = np.genfromtxt(io.StringIO(z.read("bcm.csv").decode()), delimiter=",", names=True)
    assert bcm["bcm_z_m"][0] == pytest.approx(default_jump["metrics"]["start_bcm_height_m"], abs=1e-6)
    disposition = files["glb"].headers["content-disposition"]
    assert disposition == 'attachment; filename="squat100_height80_jump.glb"'
    assert files["glb"].headers["content-type"] == "model/gltf-binary"


def test_the_pages_series_start_in_static_equilibrium_and_follow_the_jump(client, default_jump):
    s = client.get(default_jump["series"]).json()
    p, m = s["plots"], default_jump["metrics"]
    assert p["vertical_grf_bw"][0] == pytest.approx(1.0, abs=0.01)      # held still: GRF = body weight
    assert p["bcm_height_m"][0] == pytest.approx(m["start_bcm_height_m"], abs=1e-5)
    k = int(np.searchsorted(p["time_s"], m["takeoff_time_s"]))
    assert max(p["vertical_grf_bw"][k + 1:]) < 0.01                      # airborne after take-off
    assert m["peak_vertical_grf_bw"] == pytest.approx(max(p["vertical_grf_bw"]), abs=1e-3)
    frames, gltf = s["frames"], _glb(client.get(default_jump["files"]["glb"]).content)
    keys = gltf.accessors[gltf.animations[0].samplers[0].input]
    assert len(frames["time_s"]) == len(frames["bcm"]) == keys.count           # the glTF's frames
    assert frames["time_s"][-1] == pytest.approx(keys.max[0], abs=1e-6)
    assert frames["bcm"][0][1] == pytest.approx(m["start_bcm_height_m"], abs=1e-5)   # glTF: y up
    assert len(frames["activation"]) == 32 and len(s["muscle_lines"]) == 32
    nodes = {n.name for n in gltf.nodes}
    assert {line[end]["joint"] for line in s["muscle_lines"] for end in ("origin", "insertion")} <= nodes


def test_the_video_is_rendered_on_request_once(client, default_jump):
    first = client.get(default_jump["files"]["mp4"])
    assert first.status_code == 200 and first.headers["content-type"] == "video/mp4"
    assert first.content[4:8] == b"ftyp"
    assert client.get(default_jump["files"]["mp4"]).content == first.content


# ---- the cache --------------------------------------------------------------------------------------

def test_identical_inputs_give_the_same_id_and_the_same_bytes_from_the_cache(client, default_jump):
    cached_before = client.get("/api/health").json()["jumps_cached"]
    again = client.post("/api/jumps", json={"squat_percent": 100.0, "height_percent": 80.0}).json()
    assert again["id"] == default_jump["id"] and again["cached"] and again["metrics"] == default_jump["metrics"]
    assert client.get("/api/health").json()["jumps_cached"] == cached_before
    glb = client.get(default_jump["files"]["glb"])
    assert glb.content == client.get(again["files"]["glb"]).content
    assert "immutable" in glb.headers["cache-control"]
    assert client.get(f"/api/jumps/{default_jump['id']}").json()["metrics"] == default_jump["metrics"]


def test_the_id_is_a_digest_of_the_inputs_and_of_every_version():
    versions = {"jumpsim": "0.1.0", "model": "a" * 16, "network": "b" * 16}
    key = cache_key(100.0, 80.0, versions)
    assert is_id(key) and key == cache_key(100, 80, dict(versions))
    assert key != cache_key(100.0, 80.5, versions) != cache_key(99.0, 80.0, versions)
    for name in versions:
        assert cache_key(100.0, 80.0, {**versions, name: "c" * 16}) != key


def test_the_cache_keeps_its_size_evicting_the_least_recently_used_folder_and_all(tmp_path):
    cache = JumpCache(tmp_path, size=2)
    for i, jump_id in enumerate(("a" * 16, "b" * 16, "c" * 16)):
        with cache.filling(jump_id) as folder:
            (folder / "jump.glb").write_bytes(b"x")
        cache.put(jump_id, {"squat_percent": 100.0, "height_percent": 50.0 + i}, {})
        if i == 1:
            cache.get("a" * 16)                      # a used again: b is now the least recent
    assert cache.get("b" * 16) is None and not (tmp_path / ("b" * 16)).exists()
    assert cache.get("a" * 16).file("jump.glb") is not None and len(cache) == 2


def test_a_failed_job_leaves_nothing_under_its_id(tmp_path):
    cache = JumpCache(tmp_path, size=2)
    with pytest.raises(RuntimeError):
        with cache.filling("d" * 16) as folder:
            (folder / "jump.glb").write_bytes(b"half")
            raise RuntimeError("the worker died")
    assert list(tmp_path.iterdir()) == []


# ---- bad input: 422 naming the field, the value and the range -------------------------------------

GOOD = {"squat_percent": 100, "height_percent": 80}
BAD_BODIES = [
    ({**GOOD, "squat_percent": 131}, "squat_percent", 131),
    ({**GOOD, "squat_percent": 79.9}, "squat_percent", 79.9),
    ({**GOOD, "height_percent": 49}, "height_percent", 49),
    ({**GOOD, "height_percent": 100.5}, "height_percent", 100.5),
    ({**GOOD, "squat_percent": "95"}, "squat_percent", "95"),
    ({**GOOD, "height_percent": True}, "height_percent", True),
    ({**GOOD, "squat_percent": None}, "squat_percent", None),
    ({**GOOD, "squat_percent": [100]}, "squat_percent", [100]),
]
RANGES = {"squat_percent": "[80, 130] %", "height_percent": "[50, 100] %"}


@pytest.mark.parametrize("body, field, value", BAD_BODIES)
def test_a_value_out_of_range_or_of_the_wrong_type_is_a_422_naming_field_value_and_range(client, body, field, value):
    r = client.post("/api/jumps", json=body)
    assert r.status_code == 422
    [problem] = r.json()["detail"]
    assert problem["field"] == field and problem["value"] == value
    assert problem["message"].startswith(f"{field} = {value!r}:") and RANGES[field] in problem["message"]


@pytest.mark.parametrize("raw, value", [(b'{"squat_percent": NaN, "height_percent": 80}', "nan"),
                                        (b'{"squat_percent": Infinity, "height_percent": 80}', "inf")])
def test_a_non_finite_number_is_a_422_not_a_500(client, raw, value):
    r = client.post("/api/jumps", content=raw, headers={"content-type": "application/json"})
    assert r.status_code == 422
    [problem] = r.json()["detail"]
    assert problem["field"] == "squat_percent" and problem["value"] == value
    assert f"squat_percent = {value}: must be a number in [80, 130] %" == problem["message"]


@pytest.mark.parametrize("raw, field, says", [
    (json.dumps({"height_percent": 80}).encode(), "squat_percent", "squat_percent: missing; give a number in [80, 130] %"),
    (json.dumps({**GOOD, "speed": 2}).encode(), "speed", "not a field; the fields are squat_percent, height_percent"),
    (b"[100, 80]", "body", "body = [100, 80]:"),
    (b'{"squat_percent": 100, "height_perc', "body", "body: not valid JSON"),
    (b"", "body", "body: missing"),
])
def test_a_malformed_body_is_a_422_that_says_what_to_send(client, raw, field, says):
    r = client.post("/api/jumps", content=raw, headers={"content-type": "application/json"})
    assert r.status_code == 422
    problems = r.json()["detail"]
    assert any(p["field"] == field and says in p["message"] for p in problems), problems
    assert all("message" in p for p in problems)


@pytest.mark.parametrize("query, value", [("", None), ("?squat_percent=abc", "abc"), ("?squat_percent=79", 79.0),
                                          ("?squat_percent=130.5", 130.5), ("?squat_percent=nan", "nan")])
def test_a_bad_pose_query_is_a_422_naming_field_value_and_range(client, query, value):
    r = client.get(f"/api/pose{query}")
    assert r.status_code == 422
    [problem] = r.json()["detail"]
    assert problem["field"] == "squat_percent" and problem["value"] == value
    assert RANGES["squat_percent"] in problem["message"]


def test_a_body_over_the_limit_is_refused_before_it_is_read(client):
    big = json.dumps({**GOOD, "pad": "x" * 5000}).encode()
    assert client.post("/api/jumps", content=big, headers={"content-type": "application/json"}).status_code == 413
    chunked = client.post("/api/jumps", content=iter([big[:3000], big[3000:]]),
                          headers={"content-type": "application/json"})
    assert chunked.status_code == 413 and "4096 bytes" in chunked.json()["detail"]


# ---- files only by id and format name ---------------------------------------------------------------

def test_an_unknown_id_or_format_is_a_404(client, default_jump):
    assert client.get("/api/jumps/0123456789abcdef/glb").status_code == 404
    assert client.get("/api/jumps/0123456789abcdef").status_code == 404
    r = client.get(f"/api/jumps/{default_jump['id']}/obj")
    assert r.status_code == 404 and "glb, bvh, mot, csv, json, mp4" in r.json()["detail"]


@pytest.mark.parametrize("path", [
    "/api/jumps/..%2F..%2F..%2F..%2Fetc%2Fpasswd/glb",
    "/api/jumps/{id}/..%2F..%2F..%2F..%2F..%2Fetc%2Fpasswd",
    "/api/jumps/{id}/..%2Fseries.json",
    "/api/jumps/{id}/%2Fetc%2Fpasswd",
    "/api/jumps/%2e%2e/json",
    "/api/jumps/{id}%2F..%2F..%2F/json",
    "/..%2F..%2F..%2Fpyproject.toml",
    "/assets/..%2F..%2Fapp.py",
])
def test_a_path_in_the_request_never_reaches_the_disk(client, default_jump, path):
    r = client.get(path.replace("{id}", default_jump["id"]))
    assert r.status_code == 404
    assert b"root:" not in r.content and b"import" not in r.content


# ---- documented, and answering while it works ------------------------------------------------------

def test_the_openapi_page_documents_every_route_and_the_ranges(client):
    spec = client.get("/openapi.json").json()
    assert {"/api/jumps", "/api/jumps/{jump_id}", "/api/jumps/{jump_id}/{fmt}", "/api/jumps/{jump_id}/series",
            "/api/pose", "/api/health"} <= set(spec["paths"])
    request = spec["components"]["schemas"]["JumpRequest"]["properties"]
    assert (request["squat_percent"]["minimum"], request["squat_percent"]["maximum"]) == (80, 130)
    assert (request["height_percent"]["minimum"], request["height_percent"]["maximum"]) == (50, 100)
    assert client.get("/docs").status_code == 200


def test_health_answers_while_a_jump_is_being_made(client):
    answer = {}
    job = threading.Thread(target=lambda: answer.update(
        jump=client.post("/api/jumps", json={"squat_percent": 100, "height_percent": 60})))
    job.start()
    waiting, deadline = [], time.monotonic() + 600
    while job.is_alive() and time.monotonic() < deadline:
        waiting.append(client.get("/api/health").json()["jobs_waiting"])
        time.sleep(0.01)
    job.join()
    assert answer["jump"].status_code == 200
    assert 1 in waiting, "health was asked during the job and saw it waiting"


def test_the_start_posture_bends_the_gltf_knee_by_the_squats_knee_flexion(client, default_jump, squat):
    pose = client.get("/api/pose?squat_percent=100").json()
    assert pose["knee_flexion_deg"] == pytest.approx(squat.knee_flexion_deg)
    assert pose["bcm_height_m"] == pytest.approx(default_jump["metrics"]["start_bcm_height_m"], abs=1e-9)
    rest = {n.name: n.rotation for n in _glb(client.get(default_jump["files"]["glb"]).content).nodes}
    assert set(pose["joints"]) <= set(rest)
    for side in "lr":
        bend = Rotation.from_quat(rest[f"knee_{side}"]).inv() * Rotation.from_quat(pose["joints"][f"knee_{side}"]["rotation"])
        assert np.degrees(bend.magnitude()) == pytest.approx(squat.knee_flexion_deg, abs=0.01)
    assert pose["activation"]["VASTI_r"] > pose["activation"]["RECTF_r"] > 0   # the knee is held by the vasti


# ---- the pieces -------------------------------------------------------------------------------------

def test_muscle_lines_on_the_skeleton_land_on_the_models_attachment_points_in_any_pose(model, squat):
    rig, anchors = Rig(model), {a["muscle"]: a for a in muscle_anchors(model)}
    motion = Motion.from_qpos(squat.qpos, model)
    pos, rot = rig.frames(motion)
    for name, line in muscle_lines().items():
        for end in ("origin", "insertion"):
            body = model.body(line[end]["body"]).id
            want = (motion.xmat[0, body] @ line[end]["pos"] + motion.xpos[0, body]) @ MJ_TO_GLTF.T
            j = rig.names.index(anchors[name][end]["joint"])
            got = rot[0, j] @ anchors[name][end]["offset"] + pos[0, j]
            assert np.allclose(got, want, atol=2e-5), (name, end)


def test_a_job_asked_for_twice_runs_once_and_outlives_a_request_that_stopped_waiting():
    runs = []

    async def job():
        runs.append(1)
        await asyncio.sleep(0.2)
        return 42

    async def main():
        inflight = {}
        with pytest.raises(JobTimeout):
            await once(inflight, "k", job, timeout_s=0.01)
        assert "k" in inflight
        assert await asyncio.gather(once(inflight, "k", job, 5), once(inflight, "k", job, 5)) == [42, 42]
        assert runs == [1] and inflight == {}
    asyncio.run(main())


def test_a_job_goes_to_the_process_that_knows_its_squat_unless_that_one_is_much_busier(network_option):
    workers = Workers(network_option or "unused.json", processes=2)   # no process starts before a job
    try:
        a, b = workers._workers
        a.squats.add(95.0)
        a.pending, b.pending = AFFINITY_SLACK, 0
        assert workers._choose(95.0) is a
        a.pending += 1
        assert workers._choose(95.0) is b
        assert workers._choose(110.0) is b
    finally:
        workers.close()


def test_jobs_beyond_the_bound_are_refused_not_queued(network_option):
    from jumpsim.web.app import network_file
    workers = Workers(str(network_file(network_option)), processes=1, max_queued=1)

    async def main():
        first = asyncio.ensure_future(workers.run(100.0, time.sleep, 0.2))
        await asyncio.sleep(0)
        with pytest.raises(Busy):
            await workers.run(100.0, time.sleep, 0.0)
        await first
    try:
        asyncio.run(main())
    finally:
        workers.close()


# ---- the command ------------------------------------------------------------------------------------

def test_serve_refuses_a_missing_network_or_a_bad_port_with_exit_2(capsys, tmp_path):
    from jumpsim.cli import main
    assert main(["serve", "--network", str(tmp_path / "none.json")]) == 2
    assert f"network {str(tmp_path / 'none.json')!r}: no such file" in capsys.readouterr().err
    assert main(["serve", "--port", "70000"]) == 2
    assert "--port = 70000: must be an integer in [0, 65535]" in capsys.readouterr().err


def test_serve_listens_on_loopback_by_default_and_warns_what_another_address_exposes(monkeypatch, capsys,
                                                                                     network_option):
    import uvicorn
    from jumpsim.cli import main
    calls = []
    monkeypatch.setattr(uvicorn, "run", lambda app, **kw: calls.append(kw))
    extra = ["--network", network_option] if network_option else []
    assert main(["serve", *extra]) == 0
    assert calls[-1]["host"] == "127.0.0.1" and calls[-1]["port"] == 8000
    assert "no login" not in capsys.readouterr().err
    assert main(["serve", "--host", "0.0.0.0", "--port", "8123", *extra]) == 0
    err = capsys.readouterr().err
    assert calls[-1]["host"] == "0.0.0.0" and "anyone who can reach this machine on port 8123" in err
    assert "no login and no TLS" in err


def test_a_landing_jump_is_its_own_jump_with_its_landing_figures(client, default_jump):
    r = client.post("/api/jumps", json={**GOOD, "landing": True})
    assert r.status_code == 200, r.text
    jump = r.json()
    assert jump["landing"] is True and jump["id"] != default_jump["id"] and default_jump["landing"] is False
    m = jump["metrics"]
    assert m["landing"] is True and m["touchdown_time_s"] > m["takeoff_time_s"]
    assert m["flight_height_m"] == pytest.approx(default_jump["metrics"]["flight_height_m"], abs=1e-12)
    series = client.get(jump["series"]).json()
    assert series["plots"]["time_s"][-1] > 0.6  # the page plays the whole window


@pytest.mark.parametrize("value", ["yes", 1, None])
def test_a_landing_that_is_not_a_boolean_is_a_422_naming_it(client, value):
    r = client.post("/api/jumps", json={**GOOD, "landing": value})
    assert r.status_code == 422
    [problem] = r.json()["detail"]
    assert problem["field"] == "landing" and problem["value"] == value and problem["allowed"] == "true or false"
    assert problem["message"] == f"landing = {value!r}: must be true or false"


# ---- the countermovement jump (motion "cmj", experimental) ------------------------------------------
# Only behaviour and ranges: the CMJ network may be a small stand-in (depths 95..100) until the real one ships.

CMJ = {"motion": "cmj", "depth_percent": 97, "height_percent": 80}


@pytest.fixture(scope="module")
def cmj_jump(client):
    response = client.post("/api/jumps", json=CMJ)
    assert response.status_code == 200, response.text
    return response.json()


def test_a_cmj_request_gives_a_countermovement_jump_with_its_depth_and_dip(cmj_jump, default_jump):
    j, m = cmj_jump, cmj_jump["metrics"]
    assert j["motion"] == "cmj" and j["depth_percent"] == 97.0 and j["squat_percent"] is None
    assert j["height_percent"] == 80.0 and j["landing"] is False and is_id(j["id"]) and j["id"] != default_jump["id"]
    assert m["motion"] == "cmj" and m["depth_percent"] == 97.0 and m["squat_percent"] is None
    assert m["took_off"] and m["flight_height_m"] > 0
    assert m["lowest_bcm_height_m"] < m["start_bcm_height_m"] - 0.1      # it dips from standing
    assert m["start_bcm_height_m"] > default_jump["metrics"]["start_bcm_height_m"]   # standing, not squatting
    assert 0 <= m["unloading_grf_bw"] < 1 and m["lowest_bcm_percent"] > 0
    assert set(j["files"]) == set(FORMATS)


def test_the_sj_request_is_unchanged_and_says_its_motion(client, default_jump):
    assert default_jump["motion"] == "sj" and default_jump["depth_percent"] is None
    assert default_jump["metrics"]["squat_percent"] == 100.0 and "depth_percent" not in default_jump["metrics"]
    again = client.post("/api/jumps", json={**GOOD, "motion": "sj"}).json()
    assert again["id"] == default_jump["id"] and again["cached"]


def test_a_cmj_files_and_series_are_its_own(client, cmj_jump):
    files = {fmt: client.get(link) for fmt, link in cmj_jump["files"].items() if fmt in ("glb", "json")}
    assert files["json"].json() == cmj_jump["metrics"]
    assert files["glb"].headers["content-disposition"] == 'attachment; filename="cmj_depth97_height80_jump.glb"'
    s, m = client.get(cmj_jump["series"]).json(), cmj_jump["metrics"]
    assert s["motion"] == "cmj" and 0 < s["lowest_bcm_s"] < s["takeoff_s"] == m["takeoff_time_s"]
    p = s["plots"]
    k = int(np.searchsorted(p["time_s"], s["lowest_bcm_s"]))
    assert p["bcm_height_m"][k] == pytest.approx(m["lowest_bcm_height_m"], abs=1e-5)
    assert p["bcm_height_m"][0] == pytest.approx(m["start_bcm_height_m"], abs=1e-5)
    assert min(p["vertical_grf_bw"][:k]) == pytest.approx(m["unloading_grf_bw"], abs=1e-3)   # the unloading
    assert client.get(f"/api/jumps/{cmj_jump['id']}").json()["motion"] == "cmj"


def test_a_cmj_video_is_rendered_for_the_cmj(client, cmj_jump):
    video = client.get(cmj_jump["files"]["mp4"])
    assert video.status_code == 200 and video.content[4:8] == b"ftyp"
    assert video.headers["content-disposition"] == 'attachment; filename="cmj_depth97_height80_jump.mp4"'


def test_a_cmj_without_a_depth_dips_to_100_percent(client, cmj_jump):
    r = client.post("/api/jumps", json={"motion": "cmj", "height_percent": 80})
    assert r.status_code == 200, r.text
    j = r.json()
    assert j["depth_percent"] == 100.0 and j["metrics"]["depth_percent"] == 100.0 and j["id"] != cmj_jump["id"]


def test_the_id_tells_the_motion_and_the_depth():
    versions = {"jumpsim": "0.1.0", "model": "a" * 16, "network": "b" * 16}
    sj = cache_key(100.0, 80.0, versions)
    cmj = cache_key(None, 80.0, versions, motion="cmj", depth_percent=100.0)
    assert is_id(cmj) and cmj != sj
    assert cmj != cache_key(None, 80.0, versions, motion="cmj", depth_percent=95.0)
    assert cmj == cache_key(None, 80, dict(versions), motion="cmj", depth_percent=100)


MOTIONS_ALLOWED = "'sj' (squat jump) or 'cmj' (countermovement jump)"
CMJ_BAD = [
    ({**CMJ, "motion": "squat"}, "motion", "squat", MOTIONS_ALLOWED),
    ({**CMJ, "motion": 1}, "motion", 1, MOTIONS_ALLOWED),
    ({**CMJ, "motion": None}, "motion", None, MOTIONS_ALLOWED),
    ({**CMJ, "depth_percent": 79}, "depth_percent", 79, "[80, 120] %"),
    ({**CMJ, "depth_percent": 120.5}, "depth_percent", 120.5, "[80, 120] %"),
    ({**CMJ, "depth_percent": "95"}, "depth_percent", "95", "[80, 120] %"),
    ({**CMJ, "depth_percent": True}, "depth_percent", True, "[80, 120] %"),
    ({**CMJ, "depth_percent": None}, "depth_percent", None, "[80, 120] %"),
    ({**CMJ, "squat_percent": 100}, "squat_percent", 100, "not given with motion 'cmj'"),
    ({"motion": "cmj", "squat_percent": 95, "height_percent": 80}, "squat_percent", 95, "takes depth_percent"),
    ({**GOOD, "depth_percent": 95}, "depth_percent", 95, "not given with motion 'sj'"),
    ({**GOOD, "motion": "sj", "depth_percent": 95}, "depth_percent", 95, "takes squat_percent"),
]


@pytest.mark.parametrize("body, field, value, allowed", CMJ_BAD)
def test_a_bad_motion_or_start_is_a_422_naming_field_value_and_what_is_allowed(client, body, field, value, allowed):
    r = client.post("/api/jumps", json=body)
    assert r.status_code == 422, r.text
    [problem] = r.json()["detail"]
    assert problem["field"] == field and problem["value"] == value
    assert allowed in problem["allowed"] and allowed in problem["message"]
    assert problem["message"].startswith(f"{field} = ")


def test_the_fields_of_a_request_name_the_motion_and_the_depth(client):
    r = client.post("/api/jumps", json={**CMJ, "squat": 95})
    [problem] = r.json()["detail"]
    assert problem["message"].endswith("the fields are squat_percent, height_percent, motion, depth_percent, landing")


def test_the_cmj_start_posture_is_standing_and_says_the_dips_lowest_bcm(client, cmj_jump, default_jump):
    r = client.get("/api/pose?motion=cmj&depth_percent=97")
    assert r.status_code == 200, r.text
    pose, m = r.json(), cmj_jump["metrics"]
    assert pose["motion"] == "cmj" and pose["start"] == "standing" and pose["depth_percent"] == 97.0
    assert pose["bcm_height_m"] == pytest.approx(m["start_bcm_height_m"], abs=1e-9)
    assert pose["lowest_bcm_height_m"] < pose["bcm_height_m"] and pose["knee_flexion_deg"] < 10
    default = client.get("/api/pose?motion=cmj").json()
    assert default["depth_percent"] == 100.0 and default["joints"] == pose["joints"]   # standing at any depth
    squat = client.get("/api/pose?squat_percent=100").json()
    assert squat["motion"] == "sj" and squat["start"] == "squat"


@pytest.mark.parametrize("query, field, value, says", [
    ("?motion=cmj&squat_percent=95", "squat_percent", 95.0, "not given with motion 'cmj'"),
    ("?motion=cmj&depth_percent=130", "depth_percent", 130.0, "[80, 120] %"),
    ("?motion=jump", "motion", "jump", MOTIONS_ALLOWED),
    ("?squat_percent=95&depth_percent=95", "depth_percent", 95.0, "not given with motion 'sj'"),
])
def test_a_bad_cmj_pose_query_is_a_422_naming_field_value_and_what_is_allowed(client, query, field, value, says):
    r = client.get(f"/api/pose{query}")
    assert r.status_code == 422
    [problem] = r.json()["detail"]
    assert problem["field"] == field and problem["value"] == value and says in problem["message"]


def test_the_cmj_network_must_be_a_cmj_one_and_without_one_the_server_makes_squat_jumps(tmp_path, monkeypatch,
                                                                                        network_option):
    from fastapi.testclient import TestClient
    from jumpsim.shipped import NETWORKS
    from jumpsim.train.network import NetworkError
    from jumpsim.web import app as web_app
    sj_network = network_option or str(NETWORKS["sj"])
    with pytest.raises(NetworkError, match="a squat jump network"):
        web_app.network_file(sj_network, "cmj")
    with pytest.raises(NetworkError, match="cmj_network .*: no such file"):
        web_app.network_file(tmp_path / "none.json", "cmj")
    monkeypatch.setitem(web_app.NETWORKS, "cmj", tmp_path / "none.json")   # as if none were shipped
    assert web_app.network_file(None, "cmj") is None
    with TestClient(web_app.create_app(network_option, processes=1, cache_size=2)) as c:
        r = c.post("/api/jumps", json=CMJ)
        assert r.status_code == 503 and "no countermovement-jump network" in r.json()["detail"]
        assert "network_cmj" not in c.get("/api/health").json()["versions"]


def test_the_openapi_page_documents_the_motion_and_the_depth(client):
    spec = client.get("/openapi.json").json()
    request = spec["components"]["schemas"]["JumpRequest"]["properties"]
    assert request["motion"]["enum"] == ["sj", "cmj"] and request["motion"]["default"] == "sj"
    assert (request["depth_percent"]["minimum"], request["depth_percent"]["maximum"]) == (80, 120)
    params = {p["name"] for p in spec["paths"]["/api/pose"]["get"]["parameters"]}
    assert params == {"squat_percent", "motion", "depth_percent"}
