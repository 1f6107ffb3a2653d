"""What the experiment design takes from the identification (thesis chapter 5).

The bicycle, the three reduced rider models and the output noise model, each with where it came
from: from a measured run (its parameters, its FIR remnant, our own reduced model of it) or, without
one, the printed matrices, the published gains and an illustrative noise model, labelled as such.

Examples
--------
>>> d = design_inputs(None, refit=None)
>>> d.bike_source, sorted(d.models)
('thesis section 3-1-2 matrices', [3.2, 4.3, 7.4])
"""
from __future__ import annotations

from dataclasses import dataclass

from bikeid_core import validate
from bikeid_core.data.preprocess import preprocess
from bikeid_core.design.noise import NoiseModel, noise_model_from_run, white_noise_model
from bikeid_core.design.reduced import reduced_models
from bikeid_core.ident import fir
from bikeid_core.ident.output_error import fit_gains
from bikeid_core.ident.problem import problem_from_fir
from bikeid_core.ident.chain import identify_reduced
from bikeid_core.models.rider import GAIN_NAMES
from bikeid_core.models.whipple import WhippleModel, thesis_model
from bikeid_core.unavailable import is_missing

__all__ = ["DesignInputs", "MISSING_RUN", "design_inputs"]


@dataclass(frozen=True)
class DesignInputs:
    """Everything chapter 5 takes from earlier chapters, with where it came from.

    Attributes
    ----------
    bike : WhippleModel
        Bicycle + rider.
    bike_source : str
        ``"run 105 parameters"`` or ``"thesis section 3-1-2 matrices"``.
    models : dict[float, ReducedModel]
        The three reduced models (:func:`reduced_models`).
    noise : NoiseModel
        Output noise model.
    data_available : bool
        Whether run 105 was found.
    message : str
        What was used instead, when something was missing (empty otherwise).
    pre : Preprocessed or None
        The pre-processed run (None without one).
    """

    bike: WhippleModel
    bike_source: str
    models: dict
    noise: NoiseModel
    data_available: bool
    message: str
    pre: object = None



#: What the design uses without a measured run (chapter 5's one missing-data note says so).
MISSING_RUN = ("The chapter uses the thesis section 3-1-2 matrices, the published Table 4-1 gains and an "
               "ILLUSTRATIVE white noise model (sigma = 0.01 rad roll, 0.05 rad steer), not a measured one.")



def design_inputs(run=None, refit: str | None = "reduction") -> DesignInputs:
    """Collect the bicycle, reduced models and noise model of chapter 5.

    With a measured run: the bicycle from its parameters, the noise
    model from its FIR remnant (:func:`noise_model_from_run`) and our own
    3.2 m/s reduced model from ``bikeid_core.ident.reduction``:

    * ``refit="reduction"``: the parametric-fitting chapter's identification
      (:func:`bikeid_core.ident.chain.identify_reduced`: seeded random starts, greedy
      reduction of section 4-2-2, the chapter's selection rule);
    * ``refit="structure"``: refit only the thesis's selected four-gain structure;
    * ``refit=None``: use the published gains.

    Without a run (``run=None`` or the stand-in of a missing run): the thesis's section 3-1-2
    matrices, the published Table 4-1
    gains and an illustrative white noise model, all labelled (:data:`MISSING_RUN`).

    Parameters
    ----------
    run : Run or Unavailable, optional
        The measured run (the thesis uses run 105), or the stand-in of a missing one
        (:class:`bikeid_core.unavailable.Unavailable`, treated as ``None``).
    refit : {"reduction", "structure", None}
        How the 3.2 m/s gains are obtained (see above).

    Returns
    -------
    DesignInputs
    """
    validate.choice("refit", refit, ("reduction", "structure", None))
    if run is None or is_missing(run):
        return DesignInputs(bike=thesis_model(), bike_source="thesis section 3-1-2 matrices",
                             models=reduced_models(), noise=white_noise_model(0.01, 0.05),
                             data_available=False, message=MISSING_RUN, pre=None)
    run_id = run.run_id
    bike = WhippleModel.from_parameters(run.parameters)
    pre = preprocess(run)
    identified = fir.identify_run(pre)
    noise = noise_model_from_run(pre, identified=identified)
    models = reduced_models()
    msg = ""
    if refit is not None:
        problem = problem_from_fir(identified, run.parameters, speed=pre.mean_speed)
        m = models[3.2]
        if refit == "reduction":
            seq, selected = identify_reduced(problem)
            res = seq[selected]
            source = (f"our identification of run {run_id} (seeded fits, greedy reduction, selected "
                      f"step {selected}: VAF {res.vaf_fir:.2f} %)")
        else:
            res = fit_gains(problem, m.theta, free=m.free)
            source = f"our refit to run {run_id} (thesis's selected structure, VAF {res.vaf_fir:.2f} %)"
        gains = {k: float(g) for k, g in zip(GAIN_NAMES, res.gains) if g != 0}
        models = reduced_models(gains, source_32=source, v_32=problem.v)
    return DesignInputs(bike=bike, bike_source=f"run {run_id} parameters", models=models, noise=noise,
                         data_available=True, message=msg, pre=pre)
