from setuptools import find_packages, setup

package_name = 'skintrace_protection'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='skintrace developers',
    maintainer_email='skintrace@example.com',
    description='Independent temperature limiter, ground-fault supervision and heater health.',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'temperature_limiter = skintrace_protection.entry:temperature_limiter',
        ],
    },
)
