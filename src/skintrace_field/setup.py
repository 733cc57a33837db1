from glob import glob

from setuptools import find_packages, setup

package_name = 'skintrace_field'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        # the register profiles (the workspace's config/field/)
        ('share/' + package_name + '/config/field', glob('../../config/field/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='skintrace developers',
    maintainer_email='skintrace@example.com',
    description='Field I/O over Modbus TCP: register profiles, the converter and temperature bridges.',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'converter_bridge = skintrace_field.entry:converter_bridge',
            'temperature_bridge = skintrace_field.entry:temperature_bridge',
        ],
    },
)
