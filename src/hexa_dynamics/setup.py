from setuptools import Extension, find_packages, setup

# The compiled physics core (hexa_dynamics.physics.compiled). IEEE results, the reference's: no
# fast-math and no contraction into fused multiply-adds, whatever the machine's default. It steps the
# Dryden turbulence too (dryden_kernels.h, in turbulent air): -fno-builtin-pow, because gcc would
# otherwise turn pow(x, 2.0) into x * x, which libm's pow (what Python's ** calls) does not always round
# the same way (the RK4 code itself calls no pow).
RK4_KERNELS = Extension(
    'hexa_dynamics_rk4',
    sources=['hexa_dynamics/physics/rk4_module.c', 'hexa_dynamics/physics/rk4_kernels.c'],
    depends=['hexa_dynamics/physics/rk4_kernels.h', 'hexa_dynamics/physics/dryden_kernels.h'],
    extra_compile_args=['-std=c11', '-O2', '-ffp-contract=off', '-fno-fast-math', '-fno-builtin-pow', '-Wall',
                        '-Wextra'],
)

# The Dryden turbulence's step alone (hexa_dynamics.physics.compiled_turbulence), built the same way: bit for
# bit the reference's (turbulence.py); -fno-builtin (every builtin, pow's among them) as it always was.
DRYDEN_KERNEL = Extension(
    'hexa_dynamics_dryden',
    sources=['hexa_dynamics/physics/dryden_module.c'],
    depends=['hexa_dynamics/physics/dryden_kernels.h'],
    extra_compile_args=[*RK4_KERNELS.extra_compile_args, '-fno-builtin'],
)

package_name = 'hexa_dynamics'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    ext_modules=[RK4_KERNELS, DRYDEN_KERNEL],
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
