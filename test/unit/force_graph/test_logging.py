"""force_graph.logging.Logger: a throttled line is printed at most once per throttle period, whatever
numbers it carries (a hold that reports its growing age once per second, not once per servo step)."""
from force_graph.logging import Logger, throttle_key


def test_lines_differing_only_in_their_numbers_are_throttled_together(capsys):
    log = Logger("/opspace_controller")
    for k in range(200):
        log.warn(f"holding: coefficients {0.09 + k * 1e-3:.3f} s old", throttle_s=60.0)
    log.warn("holding: no coefficients", throttle_s=60.0)             # another line: printed
    log.warn("refused joint state (names)", throttle_s=60.0)
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 3 and log.counts["WARN"] == 3, lines
    assert "0.090 s old" in lines[0] and lines[1].endswith("no coefficients"), lines


def test_unthrottled_lines_are_all_printed_and_keys_keep_the_words(capsys):
    log = Logger("/n")
    for k in range(5):
        log.info(f"step {k}")
    assert len(capsys.readouterr().err.splitlines()) == 5
    assert throttle_key("WARN", "wrench -1.5e-3 s old") == throttle_key("WARN", "wrench 12 s old")
    assert throttle_key("WARN", "wrench 1 s old") != throttle_key("WARN", "coefficients 1 s old")
    assert throttle_key("WARN", "x 1") != throttle_key("ERROR", "x 1")
