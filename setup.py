# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""ament_python build of unicycle_tracking; executables go to lib/unicycle_tracking."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = 'unicycle_tracking'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(include=[PACKAGE, PACKAGE + '.*']),  # not benchmarks/, test/
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE]),
        ('share/' + PACKAGE, ['package.xml']),
        ('share/' + PACKAGE + '/config', glob('config/*')),
        ('share/' + PACKAGE + '/launch', glob('launch/*.py')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='unicycle_tracking developers',
    maintainer_email='dev@unicycle-tracking.invalid',
    description='Spatial-error trajectory tracking for the kinematic unicycle on SE(2).',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'reproduce_paper = unicycle_tracking.reproduce:main',
            'reference_publisher = unicycle_tracking.nodes.reference_publisher:main',
            'unicycle_simulator = unicycle_tracking.nodes.unicycle_simulator:main',
            'tracking_controller = unicycle_tracking.nodes.tracking_controller:main',
            'path_follower = unicycle_tracking.nodes.path_follower:main',
            'physics_base = unicycle_tracking.nodes.physics_base:main',
            'fleet = unicycle_tracking.nodes.fleet:main',
            'fleet_simulator = unicycle_tracking.nodes.fleet_simulator:main',
            'stack = unicycle_tracking.nodes.stack:main',
            'recorder = unicycle_tracking.nodes.recorder:main',
            'recover_bag = unicycle_tracking.bag.recover:main',
            'experiment = unicycle_tracking.experiment:main',
            'replay = unicycle_tracking.nodes.replay:main',
            'analyze = unicycle_tracking.analyze:main',
        ],
    },
)
