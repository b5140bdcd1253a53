"""Which params-file names a node must declare: those of a section written for it alone."""

from pathlib import Path

from hexa_common.ros.params_files import addressed_but_undeclared, where_set

FILE = """\
/**:
  ros__parameters:
    position_kp: 2.0
/hexa1/hexa_dynamics:
  ros__parameters:
    mass: 1.6
    position_kp: 3.0
    qos_overrides:
      /odom:
        publisher:
          depth: 5
hexa2:
  hexa_dynamics:
    ros__parameters:
      rate_kd: 0.1
/*/hexa_dynamics:
  ros__parameters:
    rate_ki: 0.1
"""


def _declares_mass(name: str) -> bool:
    return name in {'mass', 'use_sim_time'}


def test_a_section_for_one_node_may_set_only_what_it_declares(tmp_path: Path):
    params = tmp_path / 'params.yaml'
    params.write_text(FILE)
    # The wildcard sections (/** and /*/...) reach every node and are left to the suite-wide check.
    assert addressed_but_undeclared('/hexa1/hexa_dynamics', _declares_mass, [params]) == [
        f"{params} line 7: parameter 'position_kp' is set for /hexa1/hexa_dynamics, which does not declare it"]
    # The nested form names the node through its namespace levels.
    assert addressed_but_undeclared('/hexa2/hexa_dynamics', _declares_mass, [params]) == [
        f"{params} line 15: parameter 'rate_kd' is set for /hexa2/hexa_dynamics, which does not declare it"]
    assert addressed_but_undeclared('/hexa3/hexa_dynamics', _declares_mass, [params]) == []
    assert addressed_but_undeclared('/hexa1/hexa_dynamics', lambda _name: True, [params]) == []


def test_where_set_names_the_first_line_of_a_key_in_any_section(tmp_path: Path):
    params = tmp_path / 'params.yaml'
    params.write_text(FILE)
    assert where_set('position_kp', [params]) == f'{params} line 3'
    assert where_set('rate_ki', [params]) == f'{params} line 18'
    assert where_set('missing', [params]) is None
    assert addressed_but_undeclared('/hexa1/hexa_dynamics', _declares_mass, [tmp_path / 'gone.yaml']) == []
