from glob import glob

from setuptools import find_packages, setup

package_name = 'hexa_bench'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        # Which parameters its nodes declare (names only): see hexa_common.ros.params_files.
        ('share/ament_index/resource_index/hexa_parameter_names', ['resource/parameter_names/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/scenarios', glob('scenarios/*.yaml')),
        ('share/' + package_name + '/campaigns', glob('campaigns/*.yaml')),
        # The demo's viewer layouts (hexa_bench.bringup.layouts writes them; a test keeps them current).
        ('share/' + package_name + '/layouts', glob('layouts/*')),
    ],
    install_requires=['setuptools'],
    extras_require={'test': ['pytest']},
    zip_safe=True,
    maintainer='Hexacopter suite developers',
    maintainer_email='hexa-suite@example.com',
    description='The Euler-versus-quaternion study of the seed paper, and live-run recording.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'bench_node = hexa_bench.entry:bench_node',
            'bench_study = hexa_bench.entry:bench_study',
            'hexa_suite = hexa_bench.entry:hexa_suite',
            'hexa_campaign = hexa_bench.entry:hexa_campaign',
        ],
    },
)
