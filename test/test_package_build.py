"""The two install routes produce the layout that ROS 2 tools rely on.

colcon route: `colcon build` in a temporary workspace must give `ros2 run` its
executables in lib/glider_sim/ and `ros2 launch` the ament index marker,
package.xml, config/ and launch/ under share/glider_sim/. pip route: the wheel
carries the same data files and the console scripts.

The build tools are test/build_helpers.py's.
"""
import importlib.util
import json
import os
import sys
import zipfile
from pathlib import Path

import pytest

from build_helpers import REPO, build_tools, clean_env, colcon_build, copy_source, run
from glider_sim.apps import launching
from glider_sim.errors import ConfigError

pytestmark = pytest.mark.colcon

ROS_EXECUTABLES = ('simulator', 'fleet_simulator', 'controller', 'estimator', 'recorder', 'player', 'bringup')
CONSOLE_SCRIPTS = ROS_EXECUTABLES + ('glider-sim', 'glider-plot')
REQUIRED_SHARE_FILES = ('package.xml', 'config/glider.yaml', 'launch/glider.launch.py')


def _repo_data_files():
    """Every file under config/ and launch/, relative to the repo root."""
    return sorted(p.relative_to(REPO).as_posix()
                  for folder in ('config', 'launch') for p in (REPO / folder).rglob('*')
                  if p.is_file() and '__pycache__' not in p.parts)


@pytest.fixture(scope='module')
def colcon_install(tmp_path_factory) -> Path:
    """install/glider_sim of a fresh `colcon build` of a copy of the repo."""
    return colcon_build(tmp_path_factory.mktemp('ws')) / 'glider_sim'


@pytest.fixture(scope='module')
def wheel(tmp_path_factory) -> zipfile.ZipFile:
    """The wheel that `pip install .` would install."""
    tools = build_tools()
    scratch = tmp_path_factory.mktemp('wheel')
    source = copy_source(scratch / 'src')
    run([tools / 'python', '-m', 'pip', 'wheel', '-q', '--no-deps', '--no-build-isolation',
          '-w', scratch / 'dist', source], env=clean_env(), timeout=600)
    (path,) = (scratch / 'dist').glob('glider_sim-*.whl')
    with zipfile.ZipFile(path) as archive:
        yield archive


def test_colcon_installs_executables_for_ros2_run(colcon_install):
    lib = colcon_install / 'lib' / 'glider_sim'
    for name in CONSOLE_SCRIPTS:
        assert os.access(lib / name, os.X_OK), f"{lib / name} missing or not executable"


def test_colcon_installs_ament_index_marker_and_share_files(colcon_install):
    assert (colcon_install / 'share/ament_index/resource_index/packages/glider_sim').is_file()
    share = colcon_install / 'share' / 'glider_sim'
    for relative in REQUIRED_SHARE_FILES:
        assert (share / relative).is_file(), f"{share / relative} missing"
    for relative in _repo_data_files():
        installed = share / relative
        assert installed.is_file(), f"{relative} not installed to {share}"
        assert installed.read_bytes() == (REPO / relative).read_bytes(), relative


def test_colcon_install_runs_from_the_install_tree(colcon_install, tmp_path):
    """With only the install tree on the paths (as after sourcing setup.bash), the
    package imports from there, finds its share dir through the ament index, and
    every console script resolves to a callable."""
    probe = (
        "import importlib.metadata as md, json, glider_sim\n"
        "from glider_sim.share import share_dir\n"
        "dist = md.distribution('glider_sim')\n"
        "broken = {}\n"
        "for ep in dist.entry_points.select(group='console_scripts'):\n"
        "    try:\n"
        "        assert callable(ep.load()), 'not callable'\n"
        "    except Exception as error:\n"
        "        broken[ep.name] = f'{ep.value}: {type(error).__name__}: {error}'\n"
        "print(json.dumps({'module': glider_sim.__file__, 'share': str(share_dir()),\n"
        "                  'version': dist.version, 'broken': broken}))\n")
    site_packages = next((colcon_install / 'lib').glob('python3*/site-packages'))
    result = run([sys.executable, '-c', probe], cwd=tmp_path,
                 env=clean_env(PYTHONPATH=str(site_packages),
                                 AMENT_PREFIX_PATH=str(colcon_install)))
    found = json.loads(result.stdout.strip().splitlines()[-1])
    assert Path(found['module']).is_relative_to(site_packages), found['module']
    assert Path(found['share']) == colcon_install / 'share' / 'glider_sim'
    assert found['version'] == '0.1.0'
    assert found['broken'] == {}, f"console scripts that do not load: {found['broken']}"


def test_wheel_carries_console_scripts_and_share_files(wheel):
    names = set(wheel.namelist())
    data = 'glider_sim-0.1.0.data/data/share/'
    assert data + 'ament_index/resource_index/packages/glider_sim' in names
    for relative in (*REQUIRED_SHARE_FILES, *_repo_data_files()):
        assert data + 'glider_sim/' + relative in names, f"{relative} not in the wheel"
    entry_points = wheel.read('glider_sim-0.1.0.dist-info/entry_points.txt').decode()
    for name in CONSOLE_SCRIPTS:
        assert f'\n{name} = ' in entry_points, f"console script {name} missing"


def test_share_dir_is_the_repo_in_a_source_checkout():
    from glider_sim.share import share_dir
    assert share_dir() == REPO


def test_launch_files_compile():
    launch_files = sorted((REPO / 'launch').glob('*.py'))
    assert launch_files, "launch/ has no launch file"
    for path in launch_files:
        compile(path.read_text(), str(path), 'exec')


def test_launch_file_yields_a_launch_description():
    if importlib.util.find_spec('launch_ros') is None:
        pytest.skip("launch_ros is not installable from PyPI (there is no ros-jazzy-launch-ros "
                    "or ros-jazzy-launch wheel), so the launch file can only be loaded on a ROS "
                    "install; its installation is checked by the colcon tests")
    from launch import LaunchDescription
    path = REPO / 'launch' / 'glider.launch.py'
    spec = importlib.util.spec_from_file_location('glider_launch', path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert isinstance(module.generate_launch_description(), LaunchDescription)


class _Action:
    """A stand-in for a launch action: keeps its arguments."""

    def __init__(self, *args, **kwargs):
        self.args, self.kwargs = args, kwargs


def _fake_launch(monkeypatch, values):
    """Fake launch / launch_ros modules (neither is installable from PyPI) recording what the file builds."""
    import types
    kinds = {}
    for kind in ("LaunchDescription", "DeclareLaunchArgument", "OpaqueFunction", "RegisterEventHandler",
                 "Shutdown", "LogInfo", "OnProcessExit", "Node"):
        kinds[kind] = type(kind, (_Action,), {})

    class LaunchConfiguration:
        def __init__(self, name):
            self.name = name

        def perform(self, context):          # a value given, else the declared default (as launch does)
            defaults = {n: d for n, d, _ in (*launching.GLIDER_ARGUMENTS, *launching.FLEET_ARGUMENTS)}
            return values.get(self.name, defaults[self.name])

    modules = {"launch": {"LaunchDescription": kinds["LaunchDescription"]},
               "launch.actions": {k: kinds[k] for k in ("DeclareLaunchArgument", "OpaqueFunction",
                                                         "RegisterEventHandler", "Shutdown", "LogInfo")},
               "launch.event_handlers": {"OnProcessExit": kinds["OnProcessExit"]},
               "launch.substitutions": {"LaunchConfiguration": LaunchConfiguration},
               "launch_ros": {}, "launch_ros.actions": {"Node": kinds["Node"]}}
    for name, attributes in modules.items():
        module = types.ModuleType(name)
        module.__dict__.update(attributes)
        monkeypatch.setitem(sys.modules, name, module)
    return kinds


@pytest.mark.parametrize("record", ["false", "true"])
def test_launch_shuts_down_when_any_node_exits(monkeypatch, record):
    """Every node of the launch has an OnProcessExit handler whose action is a Shutdown naming the node and
    its exit code (issue 13: flow:=nosuch stops the simulator with code 2, the launch must end too)."""
    values = {"scenario": "default", "flow": "", "real_time_factor": "0", "namespace": "/glider",
              "publish_clock": "true", "record": record, "bag": "bag"}
    kinds, _, actions = _run_launch_file(monkeypatch, "glider.launch.py", values)
    nodes = [a for a in actions if isinstance(a, kinds["Node"])]
    handlers = [a.args[0] for a in actions if isinstance(a, kinds["RegisterEventHandler"])]
    executables = [n.kwargs["executable"] for n in nodes]
    assert executables == ["simulator", "controller", "estimator"] + (["recorder"] if record == "true" else [])
    assert [h.kwargs["target_action"] for h in handlers] == nodes
    running, shutting_down = types_namespace(is_shutdown=False), types_namespace(is_shutdown=True)
    for executable, handler in zip(executables, handlers):
        log, shutdown, fail = handler.kwargs["on_exit"](types_namespace(returncode=2), running)
        assert isinstance(log, kinds["LogInfo"]) and isinstance(shutdown, kinds["Shutdown"])
        reason = shutdown.kwargs["reason"]
        assert f"/glider/{executable}" in reason and "exit code 2" in reason and log.kwargs["msg"] == reason
        with pytest.raises(launching.NodeFailed, match="exit code 2"):   # ros2 launch then exits 1
            fail.kwargs["function"](running, *fail.kwargs["args"])
        log, shutdown = handler.kwargs["on_exit"](types_namespace(returncode=0), running)   # exited, not failed
        assert "exited (code 0)" in log.kwargs["msg"] and isinstance(shutdown, kinds["Shutdown"])
        for stopped in (0, -2, -15):        # stopped by the launch's Ctrl-C: cleanly, by its SIGINT or SIGTERM
            assert handler.kwargs["on_exit"](types_namespace(returncode=stopped), shutting_down) == []
        log, shutdown, fail = handler.kwargs["on_exit"](types_namespace(returncode=1), shutting_down)
        assert "exit code 1" in log.kwargs["msg"]                # a failure while stopping is reported


def _run_launch_file(monkeypatch, name, values):
    """(the stand-in kinds, the declared arguments and their defaults, the actions its OpaqueFunction
    returns) of launch/NAME run with these launch argument values (fake launch)."""
    kinds = _fake_launch(monkeypatch, values)
    spec = importlib.util.spec_from_file_location(f'{name}_fake', REPO / 'launch' / name)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    description = module.generate_launch_description()
    declared = {a.args[0]: a.kwargs.get("default_value") for a in description.args[0]
                if isinstance(a, kinds["DeclareLaunchArgument"])}
    opaque = [a for a in description.args[0] if isinstance(a, kinds["OpaqueFunction"])]
    return kinds, declared, opaque[0].kwargs["function"](None)


def _launched(monkeypatch, **changes):
    """The Node actions the launch file builds with these launch arguments (fake launch)."""
    values = {"scenario": "default", "flow": "", "real_time_factor": "1.0", "namespace": "/glider2",
              "publish_clock": "true", "record": "false", "bag": "bag", **changes}
    kinds, declared, actions = _run_launch_file(monkeypatch, "glider.launch.py", values)
    nodes = [a for a in actions if isinstance(a, kinds["Node"])]
    return declared, {n.kwargs["executable"]: n.kwargs["parameters"][0] for n in nodes}


@pytest.mark.parametrize("text, expected", [("true", True), ("false", False), ("False", False), ("1", True)])
def test_launch_passes_publish_clock_to_the_simulator(monkeypatch, text, expected):
    """publish_clock:=false (a second vehicle, issue 13 item 1) reaches the simulator; the default is true and
    the other nodes stay on sim time either way."""
    declared, parameters = _launched(monkeypatch, publish_clock=text)
    assert declared["publish_clock"] == "true"
    assert parameters["simulator"]["publish_clock"] is expected
    assert all(parameters[n]["use_sim_time"] is True for n in ("controller", "estimator"))


def types_namespace(**kwargs):
    import types
    return types.SimpleNamespace(**kwargs)


@pytest.mark.parametrize("code, words", [(0, "exited (code 0)"), (2, "exit code 2"), (-9, "SIGKILL"),
                                          (-2, "SIGINT"), (None, "exited")])
def test_shutdown_reason_names_the_node_and_how_it_ended(code, words):
    from glider_sim.apps.launching import shutdown_reason
    reason = shutdown_reason("/glider/simulator", code)
    assert reason.startswith("/glider/simulator ") and words in reason


@pytest.mark.parametrize("record", ["false", "true"])
def test_fleet_launch_starts_one_simulator_and_a_controller_and_estimator_per_vehicle(monkeypatch, record):
    """fleet.launch.py (issue 13 item 1): one fleet_simulator process for the three gliders of the shipped
    fleet, each vehicle's controller flying that vehicle's own mission and its estimator under its
    namespace, every node with a handler that shuts the launch down when it exits."""
    values = {"scenario": "fleet", "real_time_factor": "0", "publish_clock": "true", "record": record,
              "bag": "fleet_bag", "foxglove": "0"}
    kinds, declared, actions = _run_launch_file(monkeypatch, "fleet.launch.py", values)
    assert set(declared) == set(values) and declared["scenario"] == "fleet"
    nodes = [a for a in actions if isinstance(a, kinds["Node"])]
    started = [(n.kwargs["namespace"], n.kwargs["executable"]) for n in nodes]
    expected = [("/", "fleet_simulator")] + [(ns, exe) for ns in ("/glider1", "/glider2", "/glider3")
                                             for exe in ("controller", "estimator")]
    assert started == expected + ([("/", "recorder")] if record == "true" else [])
    simulator = nodes[0].kwargs["parameters"][0]
    assert simulator["scenario"].endswith("config/scenarios/fleet.yaml") and simulator["real_time_factor"] == 0.0
    dives = [n.kwargs["parameters"][0]["dive_depth"] for n in nodes if n.kwargs["executable"] == "controller"]
    assert dives == [60, 100, 40], f"the controllers' dive depths {dives} are not their vehicles' missions"
    prefixes = [n.kwargs["parameters"][0]["frame_prefix"] for n in nodes if n.kwargs["executable"] == "controller"]
    assert prefixes == ["glider1/", "glider2/", "glider3/"]            # TF frames told apart (docs/ros.md, "TF")
    assert all(n.kwargs["parameters"][0]["use_sim_time"] is True for n in nodes[1:])
    handlers = [a.args[0] for a in actions if isinstance(a, kinds["RegisterEventHandler"])]
    assert [h.kwargs["target_action"] for h in handlers] == nodes
    reason = handlers[3].kwargs["on_exit"](types_namespace(returncode=1), types_namespace(is_shutdown=False)
                                           )[1].kwargs["reason"]
    assert reason.startswith("/glider2/controller failed (exit code 1")


def test_foxglove_and_rviz_launch_arguments(monkeypatch):
    """foxglove:=PORT runs the recorder with its live view on that port (record:=false too); rviz:=true needs
    rviz2 (on the pip route it is absent: one line); a port that is none is refused naming the argument."""
    declared, parameters = _launched(monkeypatch, foxglove="8799")
    assert declared["foxglove"] == "0" and declared["rviz"] == "false"
    assert parameters["recorder"]["foxglove_port"] == 8799
    assert "recorder" not in _launched(monkeypatch, foxglove="0")[1]
    monkeypatch.setattr(launching.shutil, "which", lambda name: None)
    with pytest.raises(ConfigError, match=r"rviz:=: RViz \(rviz2\) is not installed here"):
        _launched(monkeypatch, rviz="true")
    monkeypatch.setattr(launching.shutil, "which", lambda name: "/opt/ros/jazzy/bin/rviz2")
    kinds, _, actions = _run_launch_file(monkeypatch, "glider.launch.py", {
        "scenario": "default", "flow": "", "real_time_factor": "1.0", "namespace": "/glider", "publish_clock": "true",
        "record": "false", "bag": "bag", "foxglove": "0", "rviz": "true"})
    rviz = [a for a in actions if isinstance(a, kinds["Node"]) and a.kwargs["executable"] == "rviz2"]
    assert len(rviz) == 1 and rviz[0].kwargs["package"] == "rviz2"
    assert rviz[0].kwargs["arguments"][1].endswith("config/glider.rviz")
    with pytest.raises(ConfigError, match="foxglove:="):
        _launched(monkeypatch, foxglove="http")
