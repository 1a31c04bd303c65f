"""``fgraph bag play``: a :class:`Player`'s timed events published raw over DDS.

One publisher per (remapped) topic, created before the first message with
the QoS recorded in the bag (:func:`playback_qos`), and one ``/clock``
publisher (``qos.CLOCK``) with ``clock_hz``, unless the bag itself holds a
``/clock`` being played: then that recorded clock is the one published, the
generated one is not, and a warning says so (two clocks on one topic would
make sim-time nodes jump between them). CDR bytes go out unchanged
(``Publisher.publish_raw``). SIGINT/SIGTERM stop playback between two
publications; without ``loop`` it ends after the last message.
"""

from __future__ import annotations

import dataclasses
import gc
import signal
import sys
import threading
import time
from pathlib import Path
from typing import Callable, Sequence

from .. import progress
from .. import qos as qos_mod
from ..qos import BEST_EFFORT, TRANSIENT_LOCAL, VOLATILE, QosProfile
from .errors import BagError
from .layout import load_metadata
from .playback import CLOCK_TOPIC, CLOCK_TYPE, PlayEvent, Player, PlayOptions, PlayStats
from .qos import qos_from_yaml
from .reader import bag_files
from .scan import read_summary

#: Python thread switch interval while playing [s] (interpreter default 0.005).
PLAY_SWITCH_INTERVAL_S = 2e-4


ACK_WAIT_S = 2.0
"""After the last message: how long the player waits for reliable readers' acknowledgements [s]."""


def playback_qos(offered: Sequence[QosProfile]) -> QosProfile:
    """Publisher QoS for a topic recorded with ``offered`` profiles (one per original publisher).

    All equal: that profile. Mixed: the first, made best effort if any was and
    transient local only if all were (what subscribers of the original graph accept).
    Nothing recorded: ``qos.DEFAULT``.
    """
    if not offered:
        return qos_mod.DEFAULT
    first = offered[0]
    if all(p == first for p in offered):
        return first
    return first.replace(
        reliability=BEST_EFFORT if any(p.reliability == BEST_EFFORT for p in offered) else first.reliability,
        durability=TRANSIENT_LOCAL if all(p.durability == TRANSIENT_LOCAL for p in offered) else VOLATILE,
    )


def bag_topics(path: str | Path) -> dict[str, tuple[str, tuple[QosProfile, ...]]]:
    """Topic -> (type, offered QoS profiles) from metadata.yaml, else from the MCAP channels."""
    path = Path(path)
    if path.is_dir() and (path / "metadata.yaml").exists():
        return {t.name: (t.type_name, tuple(t.qos_profiles)) for t in load_metadata(path).topics}
    out: dict[str, tuple[str, tuple[QosProfile, ...]]] = {}
    for file in bag_files(path):
        summary = read_summary(file)
        for channel in summary.channels.values():
            schema = summary.schemas.get(channel.schema_id)
            if schema is None or channel.topic in out:
                continue
            try:
                profiles = tuple(qos_from_yaml(channel.metadata.get("offered_qos_profiles", "")))
            except ValueError as exc:
                raise BagError(f"{file}: bad offered_qos_profiles on {channel.topic}: {exc}") from None
            out[channel.topic] = (schema.name, profiles)
    return out


def bag_end_ns(path: str | Path) -> int | None:
    """Log time of the bag's last message [ns since epoch] from the MCAP summaries; None if unreadable."""
    try:
        return max(read_summary(f).statistics.message_end_time for f in bag_files(path))
    except (BagError, OSError, ValueError):
        return None


def _progress_line(player: Player, path: str | Path, loop: bool) -> tuple[progress.Bar | progress.Status, Callable]:
    """A bar over the bag time to play [s] (a status line with ``loop``) and the per-event update."""
    if not loop and (end := bag_end_ns(path)) is not None:
        t0 = player.start_ns()
        bar = progress.Bar(max(end - t0, 0) / 1e9, "playing", "s bag time", precision=1, every=64)
        return bar, lambda event: bar.set((event.bag_time_ns - t0) / 1e9)
    count = [0]
    status = progress.Status("playing", every=64)
    text = lambda: f"{count[0]} messages published"  # noqa: E731  built only when a line is due

    def update(event: PlayEvent) -> None:
        count[0] += 1
        status.update(text)
    return status, update


def play(path: str | Path, options: PlayOptions, *, domain_id: int | None = None,
         wait_for_subscribers_s: float = 0.0, delay_s: float = 0.0, log: Callable[[str], None] | None = None,
         show_progress: bool = True) -> PlayStats:
    """Publish the bag at ``path`` on the DDS domain; returns what was played.

    Args:
        path: Bag folder or one ``.mcap``.
        options: Timing, selection, remapping, /clock.
        domain_id: DDS domain (default ``ROS_DOMAIN_ID``).
        wait_for_subscribers_s: Before playing, wait up to this long [s] until every
            publisher has a matched subscriber (volatile topics lose what is sent earlier).
        delay_s: Then wait this long [s] before the first message (rosbag2's ``--delay``): our writer
            sees a new reader before that reader has matched our writer, and a volatile reader drops
            what arrives from a writer it has not matched yet.
        log: Line sink for start and end lines (default: stdout).
        show_progress: A bar on stderr over the bag time played (:mod:`force_graph.progress`;
            a status line with ``loop``); ``FG_PROGRESS=0`` turns it off too.
    """
    from ..node import Node

    out = log or progress.echo
    topics = bag_topics(path)
    wanted = [t for t in topics if options.topics is None or t in options.topics]
    if options.topics is not None and (unknown := sorted(set(options.topics) - set(topics))):
        raise BagError(f"{path}: no topic {', '.join(unknown)} in the bag")
    if options.clock_hz is not None and CLOCK_TOPIC in {options.remap.get(t, t) for t in wanted}:
        warn = log or (lambda text: print(text, file=sys.stderr, flush=True))
        warn(f"warning: the bag holds {CLOCK_TOPIC}: publishing the recorded {CLOCK_TOPIC} only "
            f"(--clock would add a second clock from bag time)")
        options = dataclasses.replace(options, clock_hz=None)
    player = Player(path, options)
    stop = threading.Event()
    node = Node("bag_player", domain_id=domain_id, install_signal_handlers=False)
    previous = {}
    if threading.current_thread() is threading.main_thread():
        for sig in (signal.SIGINT, signal.SIGTERM):
            previous[sig] = signal.signal(sig, lambda *_: stop.set())
    try:
        pubs = {}
        for topic in wanted:
            type_name, offered = topics[topic]
            target = options.remap.get(topic, topic)
            pubs[target] = node.create_publisher(type_name, target, playback_qos(offered))
        if options.clock_hz is not None:
            pubs[CLOCK_TOPIC] = node.create_publisher(CLOCK_TYPE, CLOCK_TOPIC, qos_mod.CLOCK)
        node.spin_once(0)  # announce the node in ros_discovery_info
        if wait_for_subscribers_s > 0:
            deadline = time.monotonic() + wait_for_subscribers_s
            data_pubs = [p for name, p in pubs.items() if name != CLOCK_TOPIC or CLOCK_TOPIC in wanted]
            while not stop.is_set() and time.monotonic() < deadline:
                if all(p.matched_count > 0 for p in data_pubs):
                    break
                stop.wait(0.01)
        if delay_s > 0:
            stop.wait(delay_s)
        if player.options.read_ahead:
            player.messages()
        out(f"playing {path} ({len(wanted)} topics, rate {options.rate or 'max'})")

        line, advance = _progress_line(player, path, options.loop) if show_progress else (None, None)

        def publish(event: PlayEvent) -> None:
            pubs[event.topic].publish_raw(event.data)
            if advance is not None and not event.is_clock:
                advance(event)  # a counter; the clock is read every 64 messages

        # the GIL goes back to the timing loop within 0.2 ms (default 5 ms) when the
        # prefetch thread is busy reading, so publications stay sub-millisecond on time
        switch = sys.getswitchinterval()
        sys.setswitchinterval(min(switch, PLAY_SWITCH_INTERVAL_S))
        gc.freeze()  # loaded bag and type stores out of the collector's reach: shorter pauses
        try:
            stats = PlayStats() if stop.is_set() else player.run(publish, stop=stop, sleep=stop.wait)
        finally:
            sys.setswitchinterval(switch)
            if line is not None:
                if isinstance(line, progress.Bar) and not stop.is_set():
                    line.set(line.total)  # played to the end (the last selected message may come earlier)
                line.close()
        out(f"played {stats.published} messages, {stats.clock_ticks} /clock ticks, "
            f"max lateness {stats.max_late_s * 1e3:.3f} ms")
        if not stop.is_set():      # the last samples reach reliable readers before the writers go
            deadline = time.monotonic() + ACK_WAIT_S
            for p in pubs.values():
                p.wait_for_acks(max(0.0, deadline - time.monotonic()))
        return stats
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        node.destroy()
