"""Loud failures of the model: each names the simulation time and the cause."""

from . import kernel


class ModelFault(RuntimeError):
    """The model cannot go on from this state; ``time_s`` and ``cause`` say when and why."""

    code = None

    def __init__(self, time_s: float, cause: str):
        super().__init__(f"{type(self).__name__} at t = {time_s:.6g} s: {cause}")
        self.time_s = time_s
        self.cause = cause


class SlackCableError(ModelFault):
    """The sling tension fell to zero or below: the inextensible-cable model no longer holds."""

    code = kernel.FAULT_SLACK_CABLE


class SlingHorizontalError(ModelFault):
    """The sling came near horizontal in the body frame (lz -> 0), where the (lx, ly) coordinates fail."""

    code = kernel.FAULT_SLING_HORIZONTAL


class NonFiniteStateError(ModelFault):
    """A state element is NaN or infinite."""

    code = kernel.FAULT_NONFINITE_STATE


class NonFiniteInputError(ModelFault):
    """An input (the body wrench) is NaN or infinite."""

    code = kernel.FAULT_NONFINITE_INPUT


FAULTS = {cls.code: cls for cls in (SlackCableError, SlingHorizontalError, NonFiniteStateError,
                                    NonFiniteInputError)}
