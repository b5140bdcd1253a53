from glob import glob

from setuptools import find_packages, setup

package_name = 'hexa_common'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml') + glob('config/*.xml')),
    ],
    install_requires=['setuptools'],
    extras_require={'test': ['pytest']},
    zip_safe=True,
    maintainer='Hexacopter suite developers',
    maintainer_email='hexa-suite@example.com',
    description='Vehicle description, rotations, frames, parameter specs and ROS node toolkit of the hexacopter suite.',
    license='Apache-2.0',
)
