"""A force command while every axis is motion-controlled (opspace_controller ``force_axes: []`` and
no TaskSpec) does nothing: the servo says so (``force_controlled``), the node counts and warns."""
import numpy as np

from opspace_controller.coeff_msg import make_dynamics
from opspace_controller.servo import OpspaceServo, ServoConfig
from opspace_controller.task import TaskGains, TaskSelection


def test_force_controlled_follows_the_task_selection():
    servo = OpspaceServo(make_dynamics("puma560", "tool0", (0, 1, 2, 3, 4, 5), 0.01), ServoConfig(), TaskGains())
    assert not servo.force_controlled                         # the default: pure motion
    servo.set_task(1.0, TaskSelection(sigma_f=np.array([True, True, False]), sigma_tau=np.ones(3, bool)),
                   TaskGains())
    assert servo.force_controlled                             # base z force-controlled
    servo.set_task(2.0, TaskSelection(), TaskGains())
    assert not servo.force_controlled                         # back to pure motion
