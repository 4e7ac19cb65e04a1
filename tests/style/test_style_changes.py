"""changed_frames, changed_params, frame_ranges and format_ranges."""

from mcflow.style import changed_frames, changed_params, format_ranges, frame_ranges, set_value

# Keyframes at 39 and 81 keep their values; moving the one at 60 changes exactly 40..80.
OLD = [{"frame": 0, "value": 2.0}, {"frame": 39, "value": 2.0},
       {"frame": 60, "value": 5.0}, {"frame": 81, "value": 8.0, "ease": "smooth"}]
NEW = [dict(k) for k in OLD]
NEW[2]["value"] = 6.5


def test_keyframe_edit_touches_only_40_to_80():
    assert changed_frames(OLD, NEW, range(200)) == list(range(40, 81))
    assert format_ranges(frame_ranges(changed_frames(OLD, NEW, range(200)))) == "40-80"


def test_changed_frames_within_a_window_and_order():
    assert changed_frames(OLD, NEW, range(70, 120)) == list(range(70, 81))
    assert changed_frames(OLD, NEW, [85, 50, 10, 45]) == [50, 45]


def test_plain_and_mixed_values():
    assert changed_frames(2.0, 2.0, range(10)) == []
    assert changed_frames(2.0, 3.0, range(3)) == [0, 1, 2]
    # a keyframe list that equals the plain value until frame 50, then rises
    kf = [{"frame": 50, "value": 4.0}, {"frame": 60, "value": 9.0}]
    assert changed_frames(4.0, kf, range(100)) == list(range(51, 100))
    # 6 and 6.0 evaluate equal
    assert changed_frames(6, 6.0, range(5)) == []


def test_hold_edit_changes_only_the_held_span():
    old = [{"frame": 0, "value": 1}, {"frame": 20, "value": 2, "ease": "hold"},
           {"frame": 30, "value": 3, "ease": "hold"}]
    new = [dict(k) for k in old]
    new[1]["value"] = 5
    assert changed_frames(old, new, range(50)) == list(range(20, 30))


def test_whole_styles():
    old = {"streak": {"width": OLD, "opacity": 0.8}, "ghost": {"enabled": True}}
    new = set_value(old, "streak.width", NEW)
    assert changed_frames(old, new, range(120)) == list(range(40, 81))
    assert changed_params(old, new) == ["streak.width"]
    both = set_value(new, "ghost.interval", [{"frame": 95, "value": 2}])  # new param
    assert format_ranges(frame_ranges(changed_frames(old, both, range(100)))) == "0-99"
    assert changed_params(old, both) == ["ghost.interval", "streak.width"]
    assert changed_frames(old, old, range(100)) == []
    assert changed_params(old, old) == []


def test_frame_ranges_and_format():
    assert frame_ranges([]) == []
    assert frame_ranges([5]) == [(5, 5)]
    assert frame_ranges([1, 2, 3, 7, 9, 10]) == [(1, 3), (7, 7), (9, 10)]
    assert frame_ranges([3, 1, 2, 2]) == [(1, 3)]
    assert format_ranges([(40, 80), (95, 95)]) == "40-80, 95"
    assert format_ranges(frame_ranges([0, 1, 2, 10, 12, 13])) == "0-2, 10, 12-13"
    assert format_ranges([]) == ""
