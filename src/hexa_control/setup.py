from setuptools import find_packages, setup

package_name = 'hexa_control'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        # Which parameters its nodes declare (names only): see hexa_common.ros.params_files.
        ('share/ament_index/resource_index/hexa_parameter_names', ['resource/parameter_names/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', ['config/controller.yaml']),
    ],
    install_requires=['setuptools'],
    extras_require={'test': ['pytest']},
    zip_safe=True,
    maintainer='Hexacopter suite developers',
    maintainer_email='hexa-suite@example.com',
    description='Cascaded hexacopter control and allocation, and its ROS 2 node.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'controller_node = hexa_control.node.entry:controller_node',
            'controller_host = hexa_control.node.entry:controller_host',
        ],
    },
)
