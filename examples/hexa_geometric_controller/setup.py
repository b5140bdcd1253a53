from glob import glob

from setuptools import setup

package_name = 'hexa_geometric_controller'

setup(
    name=package_name,
    version='0.1.0',
    packages=[package_name],
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml', 'README.md']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='hexa suite developers',
    maintainer_email='hexa@example.com',
    description='The geometric SE(3) controller of Lee, Leok and McClamroch, flown through the suite\'s topics.',
    license='Apache-2.0',
    entry_points={'console_scripts': ['geometric_controller = hexa_geometric_controller.node:main']},
)
