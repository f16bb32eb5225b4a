"""A C3D trial (markers and force plates) through processing and identification, against the truth.

The sample's first trial generated again from its recipe (the same seeds, so the same AHRS, head IMU and
NAV files as the bundled sample) and written as a lab would record it in C3D
(`diagrams.studies.synthetic.c3d_study.write_c3d_study`): the markers of the bundled Plug-in-Gait set
about the BVH's joints, a force plate under each foot. Processed, it must give the BVH path's centres of
mass, the true clock, and, through the pipeline, the subject's true gains and mass.
"""

import json

import numpy as np
import pytest

from data_io.analysis.marker_set import bundled_marker_set, marker_kinematics, read_marker_set
from data_io.errors import DataFormatError
from data_io.instruments.c3d import read_c3d
from data_io.recordings import recording_path
from data_io.synthetic.sample import SAMPLE_RECIPE, sample_study
from data_io.synthetic.study import read_study
from data_io.trial_processing import c3d_file, nav_motion, process_trial
from diagrams.studies.synthetic.c3d_study import write_c3d_study
from sysid import pipeline


@pytest.fixture(scope="module")
def c3d_study(tmp_path_factory):
    return read_study(write_c3d_study(SAMPLE_RECIPE, tmp_path_factory.mktemp("c3d") / "study", subjects=[1],
                                      trials=[1, 3]))


@pytest.fixture(scope="module")
def processed(c3d_study):
    trial = c3d_study.trials[0]
    nav = nav_motion(c3d_study.nav_logs(trial.subject), c3d_study.platform["nav"])
    return process_trial(trial, c3d_study.platform, nav=nav)


def test_the_c3d_trial_holds_markers_and_two_plates_instead_of_three_files(c3d_study):
    folder = c3d_study.trials[0].folder
    assert sorted(p.name for p in folder.iterdir()) == ["ahrs.csv", "head_imu.csv", "motion_capture.c3d"]
    assert [np.degrees(t.direction) for t in c3d_study.trials] == [0.0, 90.0]
    recording = read_c3d(c3d_file(folder))
    assert len(recording.plates) == 2 and recording.analog_rate == 10 * recording.point_rate == 300.0
    assert set(bundled_marker_set().joints["LShin"]) <= set(recording.marker_names)


def test_c3d_processing_gives_the_bvh_paths_centres_of_mass_and_the_true_clock(c3d_study, processed):
    """Same trial, same joints (the markers' means): the link CoMs of the bundled BVH's processing to a
    millimetre (the BVH stores 0.1 mm and its clock comes from the foot's marker, 10 ms off); the C3D's clock
    from the plates' stomp within 2 ms of the truth."""
    sample = sample_study()
    bvh = process_trial(sample.trials[0], sample.platform,
                        nav=nav_motion(sample.nav_logs("subject01"), sample.platform["nav"]))
    assert processed.plates is not None and bvh.plates is None
    assert processed.link_coms.shape == bvh.link_coms.shape
    assert np.max(np.abs(processed.link_coms - bvh.link_coms)) < 1e-3
    truth = json.loads((c3d_study.folder / "truth" / "subject01_trial01.json").read_text())
    assert abs(processed.offsets["motion_capture"] - truth["offsets_to_ahrs_clock"]["motion_capture"]) < 2e-3
    # both plates together carry the person: their mean normal force is the weight, within 1 %
    weight = truth["mass"] * 9.807
    assert np.nanmean(processed.plates.normal_force) == pytest.approx(weight, rel=0.01)


def test_c3d_trial_through_the_pipeline_to_the_true_gains(c3d_study, tmp_path):
    """`shipbalance identify` on the C3D study of subject 1's trials at 0 and 90 degrees (one direction alone
    leaves the other axis' gain unidentified): the law that made the subject, its gains within 5 % and the
    mass within 2 % of the truth. 5 %, not the BVH path's 3 %: for the ship-vertical law the delay and the
    rate factor trade along one ridge in the ship's band, and the delay's Gauss-Newton step
    (sysid.identification._refine_delay) ends at about 200 ms for this undelayed subject, the rate factor
    0.48 for 0.28 and the gains 4 % low (issue 26, open: the delay of a ship-vertical person is not
    determined by these trials)."""
    pipeline.run_pipeline(c3d_study.folder, tmp_path / "out", stage="identify", bootstrap=0, workers=1,
                          delays=np.arange(0.0, 0.26, 0.05), calibrate=0, draws=0)  # the gains, not their bands
    got = json.loads((tmp_path / "out" / "subjects" / "subject01.json").read_text())
    truth = json.loads((c3d_study.folder / "truth" / "subject01.json").read_text())
    assert got["error_reference"] == truth["balance"]["error_reference"]
    assert got["roll_gain"] == pytest.approx(truth["balance"]["roll_gain"], rel=0.05)
    assert got["pitch_gain"] == pytest.approx(truth["balance"]["pitch_gain"], rel=0.05)
    assert got["mass_kg"] == pytest.approx(truth["mass"], rel=0.02)


def test_measured_reaction_comes_from_the_plates(c3d_study, processed):
    """The plates' normal force and centre of pressure against the inverse dynamics' on the same frames."""
    from sysid.identification import measured_reaction, trial_response
    from sysid.personal import personal_parameters
    params = personal_parameters([processed], 83.5)
    response = trial_response(processed, params)
    force, cof = measured_reaction(processed, 83.5, response.time)
    ok = response.valid & np.isfinite(force)
    assert ok.mean() > 0.8
    assert np.corrcoef(force[ok], response.reaction_force[ok, 2])[0, 1] > 0.95
    assert np.isfinite(response.measured_cof[ok]).all()


# ---- the marker sets and their errors

def test_qualisys_markers_give_a_walking_persons_centre_of_mass():
    """The real file with its marker set: the CoM about 0.93 m up, moving forward at walking speed."""
    recording = read_c3d(recording_path("ezc3d", "Qualisys.c3d"))
    kinematics = marker_kinematics(recording, bundled_marker_set("qualisys_ezc3d"))
    from data_io.analysis.body_com import centers_of_mass
    com = centers_of_mass(kinematics, bundled_marker_set("qualisys_ezc3d").joint_map).whole_body
    assert 0.88 < com[:, 2].mean() < 0.98
    speed = (com[-1, 0] - com[0, 0]) / (recording.time[-1] - recording.time[0])
    assert 1.0 < speed < 1.6  # m/s


def test_unknown_and_missing_markers_are_named(tmp_path):
    recording = read_c3d(recording_path("ezc3d", "Qualisys.c3d"))
    with pytest.raises(DataFormatError, match="LKNE") as error:
        marker_kinematics(recording, bundled_marker_set("plug_in_gait_medial"))
    assert error.value.field == "POINT:LABELS" and error.value.file == recording.path
    markers = np.array(recording.markers)
    markers[57, recording.marker_names.index("L_FLE")] = np.nan
    gappy = type(recording)(**{**recording.__dict__, "markers": markers})
    with pytest.raises(DataFormatError, match="'L_FLE'") as error:
        marker_kinematics(gappy, bundled_marker_set("qualisys_ezc3d"))
    assert error.value.frame == 57
    bad = tmp_path / "set.json"
    bad.write_text('{"joints": {"LShin": "LKNE"}}')
    with pytest.raises(DataFormatError, match="not a list") as error:
        read_marker_set(bad)
    assert error.value.field == "joints.LShin"


def test_a_c3d_trial_with_one_plate_is_refused_naming_the_file(c3d_study, tmp_path):
    import shutil
    from data_io.instruments.c3d import write_c3d
    from data_io.synthetic.study import StudyTrial
    folder = tmp_path / "trial"
    shutil.copytree(c3d_study.trials[0].folder, folder)
    recording = read_c3d(c3d_file(folder))
    write_c3d(folder / "motion_capture.c3d", point_rate=recording.point_rate, marker_names=recording.marker_names,
              markers=recording.markers)
    trial = StudyTrial(subject="subject01", trial=1, direction=0.0, folder=folder)
    with pytest.raises(DataFormatError, match="FORCE_PLATFORM|force platform") as error:
        process_trial(trial, c3d_study.platform)
    assert error.value.file == str(folder / "motion_capture.c3d")
