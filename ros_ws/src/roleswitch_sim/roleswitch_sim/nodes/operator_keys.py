"""The operator console's keys and status line, without ROS (the node is nodes/operator_console.py).

In the paper a person drives the enemy (an AmigoBot) and places and removes the "dead
robot" pole. The keys follow teleop_twist_keyboard's layout, so a ROS user's fingers
already know them (`HELP`, also shown by the console's `h`). Ctrl-C quits and stops
the enemy.

A motion key sets a command that is held (and re-sent) until another motion key or a stop.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from roleswitch_robot.core.roles import ROLES
from roleswitch_robot.core.status import ALIVE, STATUS_NAMES

HELP = """\
    u i o     forward-left  forward  forward-right
    j k l     turn left     stop     turn right
    m , .     back-left     back     back-right
    q / z     all speeds x1.1 / /1.1;  w / x linear only;  e / c turning only
    space     stop
    p         place the dead-robot pole, or remove it if it stands
    E         teleop: take the enemy out of the arena (hidden: unseen, harmless; the keys still
              carry it), or put it back where it is (an intercept takes it out, too)
    R         reset the world (capital: not pressed by accident)
    T         trial ended: every robot's learner starts its next trial (robots: reset the world by hand)
    h or ?    this help
"""

# key -> (linear direction, angular direction)
MOVES = {"i": (1, 0), "o": (1, -1), "u": (1, 1), "j": (0, 1), "l": (0, -1),
         ",": (-1, 0), ".": (-1, 1), "m": (-1, -1), "k": (0, 0), " ": (0, 0)}
# key -> (linear factor, angular factor)
SPEEDS = {"q": (1.1, 1.1), "z": (1 / 1.1, 1 / 1.1), "w": (1.1, 1.0), "x": (1 / 1.1, 1.0),
          "e": (1.0, 1.1), "c": (1.0, 1 / 1.1)}
ACTIONS = {"p": "toggle_pole", "E": "toggle_enemy", "R": "reset", "T": "trial_end", "h": "help", "?": "help"}


@dataclass
class Teleop:
    """The held command: direction times speed, changed by keys."""
    speed: float = 0.2          # [m/s] the lab's AmigoBot speed
    turn: float = 1.0           # [rad/s]
    max_speed: float = 1.0      # [m/s]
    max_turn: float = 3.0       # [rad/s]
    direction: tuple[int, int] = (0, 0)
    moved: bool = field(default=False)    # a motion key has been pressed (start re-sending)

    def command(self) -> tuple[float, float]:
        """(linear [m/s], angular [rad/s]) to send now."""
        return self.direction[0] * self.speed, self.direction[1] * self.turn

    def press(self, key: str) -> str | None:
        """Apply one key; returns the name of an action for the node ('toggle_pole',
        'reset', 'help'), 'moved' / 'speed' for a changed command, or None (unknown key)."""
        if key in MOVES:
            self.direction, self.moved = MOVES[key], True
            return "moved"
        if key in SPEEDS:
            fl, fa = SPEEDS[key]
            self.speed = min(self.speed * fl, self.max_speed)
            self.turn = min(self.turn * fa, self.max_turn)
            return "speed"
        return ACTIONS.get(key)


@dataclass
class RobotView:
    """What the status line shows of one robot."""
    state: int = ALIVE          # RobotStatus.state (ALIVE, KILLED, STUCK)
    role: str = ""              # the role it runs ('' unknown)
    fsa_state: str = ""


def role_name(role: int) -> str:
    return ROLES[role] if 0 <= role < len(ROLES) else "-"


def status_line(world: dict | None, robots: dict[str, RobotView], teleop: Teleop, width: int = 160) -> str:
    """One terminal line: iteration, mines left, enemy, pole, each robot's role and FSA
    state, the held command. `world` is None until a /world_status arrived (a real robot
    graph has none)."""
    parts = []
    if world is None:
        parts.append("no /world_status")
    else:
        parts.append(f"it {world['iteration']}")
        parts.append(f"mines {world['mines_left']}/{world['mines_total']} left")
        parts.append("enemy " + ("in the arena" if world["enemy_active"] else "out of the arena")
                     + f" ({world['enemy_x']:.1f},{world['enemy_y']:.1f})")
        parts.append("pole " + ("up" if world["dead_pole"] else "off"))
        if world["finished"]:
            parts.append("CLEARED" if world["cleared"] else "FINISHED")
    for name in sorted(robots, key=_natural):
        r = robots[name]
        if r.state != ALIVE:
            parts.append(f"{name} {STATUS_NAMES[r.state] if r.state < len(STATUS_NAMES) else r.state}")
        else:
            parts.append(f"{name} {r.role or '?'}/{r.fsa_state or '?'}")
    v, w = teleop.command()
    parts.append(f"cmd {v:+.2f} m/s {w:+.2f} rad/s (x{teleop.speed:.2f}, {teleop.turn:.2f})")
    line = " | ".join(parts)
    return line if len(line) <= width else line[:width - 1] + "~"


def _natural(name: str) -> tuple[str, int]:
    stem = name.rstrip("0123456789")
    digits = name[len(stem):]
    return stem, int(digits) if digits else -1
