from setuptools import Extension, find_packages, setup

# The compiled physics core (hexa_dynamics.physics.compiled). IEEE results, the reference's: no
# fast-math and no contraction into fused multiply-adds, whatever the machine's default.
RK4_KERNELS = Extension(
    'hexa_dynamics_rk4',
    sources=['hexa_dynamics/physics/rk4_module.c', 'hexa_dynamics/physics/rk4_kernels.c'],
    depends=['hexa_dynamics/physics/rk4_kernels.h'],
    extra_compile_args=['-std=c11', '-O2', '-ffp-contract=off', '-fno-fast-math', '-Wall', '-Wextra'],
)

package_name = 'hexa_dynamics'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    ext_modules=[RK4_KERNELS],
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        # Which parameters its nodes declare (names only): see hexa_common.ros.params_files.
        ('share/ament_index/resource_index/hexa_parameter_names', ['resource/parameter_names/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    extras_require={'test': ['pytest']},
    zip_safe=False,  # an extension module
    maintainer='Hexacopter suite developers',
    maintainer_email='hexa-suite@example.com',
    description='Newton-Euler hexacopter dynamics (quaternion and Euler attitude) and its ROS 2 node.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'dynamics_node = hexa_dynamics.node.entry:dynamics_node',
            'open_loop_flight = hexa_dynamics.physics.open_loop_flight:main',
        ],
    },
)
