from setuptools import find_packages, setup

package_name = 'aj_analysis'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    package_data={package_name: ['setting_notes.md']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='Actor-Judge developers',
    maintainer_email='maintainers@actor-judge.invalid',
    description='Run folders, measures, findings, figures and the reports of runs, bags, experiments and sweeps (pure Python).',
    license='Apache-2.0',
    tests_require=['pytest'],
)
