"""Scenario files are checked, every field typed and in range, before anything starts; each
error names the file, the line and the key."""

import pytest

from hexa_bench.bringup.scenario import ScenarioError, load

GOOD = 'duration: 5.0\nmode: position\nsetpoints:\n  - {t: 0.0, position: [0.0, 0.0, 1.0]}\n'


@pytest.mark.parametrize('content, line, words', [
    (GOOD.replace('t: 0.0', 't: 1.0e+300'), 4, 't must be in [0, duration = 5]'),
    (GOOD.replace('t: 0.0', 't: 3000000000.0'), 4, 't must be in [0, duration'),
    (GOOD + '  - {t: 6.0, position: [0.0, 0.0, 2.0]}\n', 5, 'never be flown'),
    (GOOD.replace('[0.0, 0.0, 1.0]', '[0.0, 1.0e+9, 1.0]'), 4, 'position must be within'),
    (GOOD + 'study: {max_n: lots}\n', 5, 'max_n must be a number'),
    (GOOD + 'study: {repeats: 2.5}\n', 5, 'repeats must be a whole number'),
    (GOOD + 'study: {count: 1}\n', 5, 'count must be a whole number in [2, 50]'),
    (GOOD + 'euler_shadow: "false"\n', 5, 'euler_shadow must be true or false'),
    ('duration: 3.0\nmode: attitude\nsetpoints:\n  - {t: 1.0, altitude: 5.0, flip_duration: 2.5}\n', 4,
     'the flip would end at 3.5 s'),
])
def test_a_bad_field_is_named_with_its_file_and_line(tmp_path, content, line, words):
    path = tmp_path / 'bad.yaml'
    path.write_text(content)
    with pytest.raises(ScenarioError) as raised:
        load(path)
    message = str(raised.value)
    assert message.startswith(f'{path}: line {line}:') and words in message, message


def test_a_good_file_loads(tmp_path):
    path = tmp_path / 'good.yaml'
    path.write_text(GOOD + 'study: {max_n: 1000, repeats: 1, count: 2}\neuler_shadow: true\n')
    scenario = load(path)
    assert scenario.euler_shadow and scenario.study == {'enabled': True, 'max_n': 1000, 'repeats': 1, 'count': 2}
