from glob import glob

from setuptools import find_packages, setup

package_name = 'skintrace_bringup'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/launch', glob('launch/*.launch.yaml')),
        # the workspace's config/ (parameter files) is installed with the launch files
        ('share/' + package_name + '/config', glob('../../config/*.yaml')
         + glob('../../config/*.xml')),
        # the saved Foxglove / Lichtblick layout
        ('share/' + package_name + '/config/foxglove', glob('../../config/foxglove/*.json')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='skintrace developers',
    maintainer_email='skintrace@example.com',
    description='skintrace launch files, runner, bag tools and CLI.',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'bag_recorder = skintrace_bringup.entry:bag_recorder',
            'bag_player = skintrace_bringup.entry:bag_player',
            'foxglove_bridge = skintrace_bringup.entry:foxglove_bridge',
            'skintrace_cli = skintrace_bringup.cli:main',
            'node_container = skintrace_bringup.entry:node_container',
            'opcua_gateway = skintrace_bringup.entry:opcua_gateway',
            'field_device = skintrace_bringup.entry:field_device',
        ],
    },
)
