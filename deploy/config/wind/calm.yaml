# Issue 12 scenario: the delivery flight (../mission.yaml) in calm air, the paper's case.
base: ../mission.yaml
