"""One definition of each vocabulary : the core's status, roles, marker commands
and events are the message constants, and every layout table fills its slots exactly."""
from __future__ import annotations

import pytest

from conftest import ROOT, requires_ros
from roleswitch_robot.core import events, layout, params, percept, roles, status
from roleswitch_sim.world import world_layout


def _constants(module, prefix: str, exclude: tuple[str, ...] = ()) -> dict[str, int]:
    return {k: v for k, v in vars(module).items()
            if k.startswith(prefix) and k.isupper() and isinstance(v, int) and k not in exclude}


@pytest.mark.parametrize("module, prefix, count, exclude", [
    (layout, "R_", "N_ROBOT", ()),
    (world_layout, "W_", "N_W", ()),
    (world_layout, "WP_", "N_WP", ()),
    (params, "P_", "N_PARAMS", ()),
    (events, "EV_", "N_EV", ()),
])
def test_a_layout_table_has_every_slot_once(module, prefix, count, exclude):
    slots = _constants(module, prefix, exclude)
    values = sorted(slots.values())
    assert values == list(range(getattr(module, count))), \
        {v: [k for k, x in slots.items() if x == v] for v in set(values) if values.count(v) > 1} or values


def test_the_percept_row_has_every_slot_once():
    names = ("EN_", "DD_", "MI_", "MK_", "BA_", "RB_", "OB_")
    slots = {k: v for k, v in vars(percept).items() if k.startswith(names) and isinstance(v, int)}
    assert sorted(slots.values()) == list(range(percept.N_PERCEPT))


def test_event_names_follow_the_codes():
    assert len(events.EVENT_NAMES) == events.N_EV
    for name, code in _constants(events, "EV_").items():
        assert events.EVENT_NAMES[code].replace("MINE_", "").replace("ROBOT_", "").replace("ENEMY_", "") \
            .replace("MARKER_", "") in name.replace("EV_", "").replace("MARKER_", ""), (name, code)


def test_the_world_uses_the_core_events():
    for name in _constants(events, "EV_"):
        assert getattr(world_layout, name) == getattr(events, name)


@requires_ros
def test_core_vocabularies_are_the_message_constants():
    from roleswitch_msgs.msg import BehaviourEvent, Blob, MarkerRequest, RobotStatus, Role
    for name in status.STATUS_NAMES:
        assert getattr(RobotStatus, name) == getattr(status, name)
    for i, name in enumerate(roles.ROLES):
        assert getattr(Role, name) == i == getattr(roles, name)
    assert Role.NONE == roles.NO_ROLE
    for code in events.MESSAGE_EVENTS:
        assert getattr(BehaviourEvent, events.EVENT_NAMES[code]) == code
    msg_events = {k for k, v in vars(BehaviourEvent).items() if k.isupper() and isinstance(v, int)}
    assert msg_events == {events.EVENT_NAMES[c] for c in events.MESSAGE_EVENTS}
    for i, kind in enumerate(percept.KIND_NAMES):
        assert getattr(Blob, f"KIND_{kind}") == i
    # MarkerRequest's actions are a message's own numbering; the world's marker command is
    # layout.MARKER_*: robot_io.marker_command is the one translation
    assert {MarkerRequest.PLACE, MarkerRequest.REMOVE} == {0, 1}
    assert (layout.MARKER_NONE, layout.MARKER_PLACE, layout.MARKER_REMOVE) == (0.0, 1.0, 2.0)


# ---------------------------------------------------------------- package.xml: every import declared
# python module -> its rosdep key (ROS packages are their own key)
ROSDEP_KEYS = {"numpy": "python3-numpy", "cv2": "python3-opencv", "yaml": "python3-yaml",
               "matplotlib": "python3-matplotlib", "tqdm": "python3-tqdm"}
FROM_PYPI = {"numba", "mcap", "mcap_ros2", "dask", "distributed", "llvmlite", "pettingzoo", "gymnasium"}   # requirements.txt, said in a comment


def _imports(pkg_dir) -> set[str]:
    import ast
    out = set()
    for f in pkg_dir.rglob("*.py"):
        for node in ast.walk(ast.parse(f.read_text(), str(f))):
            if isinstance(node, ast.Import):
                out |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                out.add(node.module.split(".")[0])
    return out


@pytest.mark.parametrize("package", ["roleswitch_robot", "roleswitch_sim"])
def test_package_xml_declares_every_import(package):
    import re
    import sys
    src = ROOT / "ros_ws" / "src" / package
    declared = set(re.findall(r"<(?:exec_|build_)?depend>([^<]+)</", (src / "package.xml").read_text()))
    missing = []
    for mod in sorted(_imports(src / package) - set(sys.stdlib_module_names) - {package, "__future__", "setuptools"}):
        if mod in FROM_PYPI:
            continue
        key = ROSDEP_KEYS.get(mod, mod)
        if key not in declared:
            missing.append(f"{mod} (rosdep key {key})")
    assert not missing, f"{package}/package.xml lacks: {', '.join(missing)}"
    if _imports(src / package) & FROM_PYPI:
        assert "requirements.txt" in (src / "package.xml").read_text()


def test_the_fsa_time_slots_follow_the_fsa_states():
    from roleswitch_robot.core.fsa import FSA_NAMES
    assert layout.R_FSA_T9 - layout.R_FSA_T0 + 1 == len(FSA_NAMES) and layout.R_FSA_T9 < layout.R_MK_BEST < layout.N_ROBOT


# ---------------------------------------------------------------- state by name
_LAYOUT_MODULES = ("core.layout", "core.params", "core.percept", "world.world_layout")
_COLUMN = ("R_", "W_", "WP_", "M_", "K_", "P_", "OB_", "EN_", "DD_", "MI_", "MK_", "BA_", "RB_")
_STATE_ARRAYS = {"R", "P", "Q", "V", "M", "K", "W", "H", "S", "E", "wp", "params"}
# Still indexing by column, each with why it waits (a test of its own will hold them too):
PENDING: set[str] = set()


def _column_uses(path) -> list[str]:
    import ast
    tree = ast.parse(path.read_text())
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.endswith(_LAYOUT_MODULES):
            out += [f"{path.name}:{node.lineno} imports {a.name}" for a in node.names
                    if a.name.startswith(_COLUMN) and a.name.isupper()]
        if isinstance(node, ast.Subscript) and isinstance(node.value, ast.Attribute) \
                and node.value.attr in _STATE_ARRAYS and isinstance(node.slice, ast.Tuple):
            out.append(f"{path.name}:{node.lineno} indexes .{node.value.attr}[...] by column")
    return out


def test_nothing_outside_the_engine_reads_state_by_a_layout_column():
    """Nodes, experiments and tools read and write world and robot state through
    named functions of world/ (Worlds) and the robot core, never by a layout constant or a
    column subscript of a state array; the files still waiting are listed, with why."""
    src = ROOT / "ros_ws" / "src"
    found, pending_seen = [], set()
    for path in sorted(src.rglob("*.py")):
        rel = path.relative_to(src).as_posix()
        if "/core/" in rel or "/world/" in rel or "/test" in rel or rel.endswith("setup.py"):
            continue
        uses = _column_uses(path)
        if rel in PENDING:
            pending_seen.add(rel)
        elif uses:
            found += [f"{rel}: {u}" for u in uses]
    assert not found, "\n".join(found)
    assert pending_seen == PENDING, PENDING - pending_seen       # a file renamed or fixed: update the list


def test_no_node_imports_the_vision_measurements():
    """vision/measure holds the developers' measurements; what runs on the graph (nodes,
    world, the robot package) never imports it."""
    src = ROOT / "ros_ws" / "src"
    bad = []
    for path in sorted(src.rglob("*.py")):
        rel = path.relative_to(src).as_posix()
        if "/vision/measure/" in rel or "/tools/" in rel or "/test" in rel or rel.endswith("setup.py"):
            continue
        text = path.read_text()
        if "vision.measure" in text or "from .measure" in text:
            bad.append(rel)
    assert not bad, bad


def test_the_column_rule_catches_a_new_use(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text("from roleswitch_sim.world.world_layout import W_EN_X\n\ndef f(w):\n    return w.H[0, 1]\n")
    assert len(_column_uses(bad)) == 2


def _imported_modules(path, package: str) -> set[str]:
    """Every module `path` (a module of `package`, dotted) imports, resolved to absolute names."""
    import ast
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = package.split(".")[:len(package.split(".")) - (node.level - 1)] if node.level else []
            out.add(".".join(base + ([node.module] if node.module else [])))
    return out


def test_the_world_and_the_robot_import_nothing_above_them():
    """The engine's world/ and the robot package sit below the experiments, tools and nodes
    that use them: none of their modules imports one of those (also not inside a function)."""
    src = ROOT / "ros_ws" / "src"
    above = ("roleswitch_sim.experiments", "roleswitch_sim.tools", "roleswitch_sim.nodes", "roleswitch_sim.vision.measure")
    bad = []
    for folder, package in ((src / "roleswitch_sim" / "roleswitch_sim" / "world", "roleswitch_sim.world"),
                            (src / "roleswitch_robot" / "roleswitch_robot", "roleswitch_robot")):
        for path in sorted(folder.rglob("*.py")):
            sub = ".".join(path.relative_to(folder).parent.parts)
            mods = _imported_modules(path, package + ("." + sub if sub else ""))
            bad += [f"{path.name} imports {m}" for m in sorted(mods) if m.startswith(above)]
    assert not bad, bad
