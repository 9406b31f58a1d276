"""``workbench train``, ``recognize``, ``evaluate`` and ``bench``.

    workbench train [--vocabulary DIR] [--split train] -o MODEL.json [--config paper|default] [--json]
    workbench recognize MODEL GESTURE.csv [--json]
    workbench evaluate ucr-wiimote --path P --axis X|Y|Z [--protocol A|B] [--json]
    workbench evaluate uwave --path DIR [--adapt] [--json]
    workbench evaluate personal --path DIR [--k 1] [--rotations N] [--adapt] [--json]
    workbench evaluate simulated-people [--people 8 --sessions 7 --repetitions 10] [--write DIR]
    workbench evaluate snr-sweep [--source people|simulated|ucr-wiimote --path P --axis X] [--json]
    workbench evaluate sample [--path DIR] [--json]
    workbench bench [--iterations 20] [--runs 5] [--case single|vocabulary|all] [--threads 1] [--json]
"""

from __future__ import annotations

import json
from pathlib import Path

from workbench.resources import sample_gestures

SAMPLE_GESTURES = sample_gestures()
CONFIG_NAMES = ("default", "paper", "resampled", "size-invariant")  # = recognizer.RECIPES


def register(subparsers) -> None:
    train = subparsers.add_parser(
        "train", help="train the gesture recogniser on a vocabulary folder and save it",
        description="One HMM per gesture from the recordings of a vocabulary folder "
                    "(the bundled sample_data/gestures by default), saved as JSON or NPZ.")
    train.add_argument("--vocabulary", default=str(SAMPLE_GESTURES), metavar="DIR",
                       help="folder of recordings (default: sample_data/gestures)")
    train.add_argument("--split", choices=("train", "test", "all"), default="train",
                       help="which files of vocabulary.json to train on (default: train)")
    train.add_argument("-o", "--output", required=True, help="model file (.json or .npz)")
    _common(train)
    train.set_defaults(handler=_train)

    recognize = subparsers.add_parser(
        "recognize", help="recognise a recorded gesture with a saved recogniser",
        description="Every gesture's log-likelihood, the winner, or 'unknown' when the best "
                    "score is below that gesture's calibrated threshold.")
    recognize.add_argument("model", help="a model saved by `workbench train`")
    recognize.add_argument("gesture", help="a recording file (.csv)")
    recognize.add_argument("--json", action="store_true", help="print one JSON object")
    recognize.set_defaults(handler=_recognize)

    evaluate = subparsers.add_parser(
        "evaluate", help="measure recognition accuracy beside 1-NN DTW",
        description="Accuracy, per-class recall and confusion of the recogniser, with the "
                    "1-NN DTW baseline on the same gestures.")
    datasets = evaluate.add_subparsers(dest="dataset", metavar="DATASET", title="datasets")
    ucr = datasets.add_parser("ucr-wiimote", help="the UCR GestureWiimote sets, one axis")
    ucr.add_argument("--path", required=True, help="the wiimote-ucr folder (X/, Y/, Z/)")
    ucr.add_argument("--axis", required=True, choices=("X", "Y", "Z", "x", "y", "z"))
    ucr.add_argument("--protocol", default="A", choices=("A", "B", "a", "b"),
                     help="A: all 300 TRAIN rows; B: one TRAIN row of each class + noise, "
                          "every row in turn")
    ucr.add_argument("--rotations", type=int, default=None, metavar="N",
                     help="protocol B: N training rows evenly spaced instead of all of them")
    _common(ucr)
    ucr.set_defaults(handler=_evaluate)
    uwave = datasets.add_parser("uwave", help="the uWave gesture library (raw layout)")
    uwave.add_argument("--path", required=True, help="folder with 'U1 (1)', 'U1 (2)', ...")
    _adapt_option(uwave)
    _common(uwave)
    uwave.set_defaults(handler=_evaluate)
    personal = datasets.add_parser(
        "personal", help="one person's recordings (<label>/*.csv), every training choice rotated",
        description="k performances of every gesture train, the rest test; every choice of "
                    "training performances in turn; mean, spread, rejection of a gesture left "
                    "out of training, accuracy with rejection beside the best label's.")
    personal.add_argument("--path", default=str(SAMPLE_GESTURES),
                          help="folder with one subfolder per gesture (default: sample_data/gestures)")
    personal.add_argument("--k", type=int, default=1, help="training performances per gesture")
    personal.add_argument("--rotations", type=int, default=None, metavar="N",
                          help="N training choices evenly spaced instead of all of them")
    personal.add_argument("--rejection-rotations", type=int, default=3, metavar="N",
                          help="training choices on which rejection is measured (default 3)")
    _adapt_option(personal)
    _common(personal)
    personal.set_defaults(handler=_evaluate)
    people = datasets.add_parser(
        "simulated-people", help="the per-person protocol on people of the simulated person model",
        description="Several simulated people, several sessions each (tempo, size, tilt, tremor, "
                    "rests and B press vary as one person's do); --write saves their folders "
                    "for `evaluate personal` instead of evaluating.")
    people.add_argument("--people", type=int, default=8)
    people.add_argument("--sessions", type=int, default=7)
    people.add_argument("--repetitions", type=int, default=10)
    people.add_argument("--rotations", type=int, default=3, metavar="N",
                        help="training choices per person (default 3)")
    people.add_argument("--rejection-rotations", type=int, default=1, metavar="N")
    people.add_argument("--write", metavar="DIR", help="write person<i>/<label>/s<ss>_r<rr>.csv")
    _adapt_option(people)
    _common(people)
    people.set_defaults(handler=_evaluate)
    sweep = datasets.add_parser("snr-sweep", help="accuracy against SNR and against magnitude")
    sweep.add_argument("--source", choices=("people", "simulated", "ucr-wiimote"), default="people")
    sweep.add_argument("--path", help="the wiimote-ucr folder, for --source ucr-wiimote")
    sweep.add_argument("--axis", default="X", choices=("X", "Y", "Z", "x", "y", "z"))
    sweep.add_argument("--snr", type=float, nargs="+", default=[1, 2, 3, 4, 5, 6, 8, 10])
    _common(sweep, default_config="paper")
    sweep.set_defaults(handler=_evaluate)
    sample = datasets.add_parser("sample", help="the bundled sample_data/gestures vocabulary")
    sample.add_argument("--path", default=str(SAMPLE_GESTURES), help="a vocabulary folder")
    _common(sample)
    sample.set_defaults(handler=_evaluate)
    evaluate.set_defaults(handler=lambda args: _missing_dataset(evaluate))

    bench = subparsers.add_parser(
        "bench", help="time the HMM against hmmlearn and the recogniser end to end",
        description="Our Baum-Welch against hmmlearn's GMMHMM (implementations 'log' and "
                    "'scaling') on the same data in this process: one model (50 sequences x 40 "
                    "frames x 3 features, 3 states x 3 full-covariance mixtures) and a 10-gesture "
                    "vocabulary of them, same iterations and initial parameters, medians of "
                    "interleaved runs; then a full vocabulary's training time and the time to "
                    "recognise one gesture.")
    bench.add_argument("--iterations", type=int, default=20,
                       help="Baum-Welch iterations for every implementation (default 20)")
    bench.add_argument("--runs", type=int, default=5,
                       help="interleaved runs per implementation; medians are reported (default 5)")
    bench.add_argument("--case", choices=("single", "vocabulary", "all"), default="all",
                       help="which Baum-Welch case to time (default all)")
    bench.add_argument("--threads", type=int, default=1,
                       help="BLAS threads during the measurement, 0 = the libraries' default "
                            "(default 1)")
    bench.add_argument("--json", action="store_true", help="print one JSON object")
    bench.set_defaults(handler=_bench)


def _common(parser, default_config="default"):
    parser.add_argument("--config", "--recipe", dest="config", choices=CONFIG_NAMES,
                        default=default_config,
                        help=f"named recogniser recipe (default: {default_config})")
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def _adapt_option(parser):
    parser.add_argument("--adapt", action="store_true",
                        help="learning from use: performances in the order performed, each "
                             "adapted with its true label after it is scored; accuracy per session")


def _missing_dataset(parser) -> int:
    parser.print_help()
    return 2


def _print(report: dict, as_json: bool, lines) -> None:
    if as_json:
        print(json.dumps(_finite(report), indent=1, allow_nan=False))
    else:
        for line in lines:
            print(line)


def _finite(value):
    """The report as plain JSON values: numpy scalars and arrays converted,
    NaN and infinities as null (strict JSON has no such numbers)."""
    import math

    import numpy as np

    if isinstance(value, np.ndarray):
        value = value.tolist()
    elif isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {str(key): _finite(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite(item) for item in value]
    if value is None or isinstance(value, (str, int, bool)):
        return value
    raise TypeError(f"cannot write {type(value).__name__} as JSON")


def _train(args) -> int:
    from workbench.capture.io import load_vocabulary
    from workbench.recognition.recognizer import GestureRecognizer

    from workbench.storage import check_output

    check_output(args.output, what="model file")  # before the training, not after
    split = None if args.split == "all" else args.split
    vocabulary = load_vocabulary(args.vocabulary, split=split)
    if not vocabulary:
        raise ValueError(f"{args.vocabulary}: no recordings to train on")
    recognizer = GestureRecognizer.from_recipe(args.config).fit(vocabulary)
    path = recognizer.save(args.output)
    report = {"model": str(path), "config": args.config, "labels": recognizer.labels_,
              "samples": {label: len(items) for label, items in vocabulary.items()},
              "thresholds": recognizer.thresholds_, "groups": recognizer.groups,
              "iterations": {k: len(v) for k, v in recognizer.training_history.items()}}
    _print(report, args.json, [f"trained {len(recognizer.labels_)} gestures "
                               f"({', '.join(recognizer.labels_)}) -> {path}"])
    return 0


def _recognize(args) -> int:
    from workbench.capture.io import load_recording
    from workbench.recognition.recognizer import GestureRecognizer

    recognizer = GestureRecognizer.load(args.model)
    prediction = recognizer.predict(load_recording(args.gesture))
    report = {"label": prediction.label, "accepted": prediction.accepted,
              "best_label": prediction.best_label, "log_likelihoods": prediction.log_likelihoods,
              "per_frame": prediction.per_frame, "threshold": prediction.threshold,
              "check": prediction.check,
              "gesture_threshold": recognizer.thresholds_.get(prediction.best_label),
              "group": recognizer.groups.get(prediction.best_label)}
    lines = [f"{prediction.label}" + ("" if prediction.accepted else
                                      f" (closest: {prediction.best_label})")]
    lines += [f"  {label:<20s} {value:12.2f}" for label, value in
              sorted(prediction.log_likelihoods.items(), key=lambda kv: -kv[1])]
    _print(report, args.json, lines)
    return 0


def _evaluate(args) -> int:
    from workbench.recognition import evaluate

    recipe = args.config
    if args.dataset == "ucr-wiimote":
        report = evaluate.evaluate_ucr(args.path, args.axis.upper(), args.protocol.upper(),
                                       recipe=recipe, rotations=args.rotations)
        title = (f"UCR GestureWiimote {report['axis']}, protocol {report['protocol']} "
                 f"(published 1-NN DTW {report['published_dtw_accuracy']:.3f})")
    elif args.dataset == "uwave":
        report = evaluate.evaluate_uwave(args.path, recipe=recipe, adapt=args.adapt)
        title = (f"uWave, {len(report['per_user'])} users (mean of per-user accuracies; worst "
                 f"{report['worst_user']:.3f})")
    elif args.dataset == "personal":
        report = evaluate.evaluate_personal(args.path, k=args.k, recipe=recipe,
                                            rotations=args.rotations, adapt=args.adapt,
                                            rejection_rotations=args.rejection_rotations)
        title = f"one person's recordings {args.path}, k = {args.k}"
    elif args.dataset == "simulated-people":
        people = range(1, args.people + 1)
        if args.write:
            written = evaluate.write_people(args.write, people, sessions=args.sessions,
                                            repetitions=args.repetitions)
            _print({"written": len(written), "folder": args.write}, args.json,
                   [f"wrote {len(written)} recordings to {args.write}"])
            return 0
        report = evaluate.evaluate_people(
            evaluate.simulated_people(people, sessions=args.sessions, repetitions=args.repetitions),
            recipe=recipe, rotations=args.rotations, adapt=args.adapt,
            rejection_rotations=args.rejection_rotations)
        title = f"{args.people} simulated people x {args.sessions} sessions (mean over people)"
    elif args.dataset == "snr-sweep":
        report = evaluate.snr_sweep(source=args.source, path=args.path, axis=args.axis.upper(),
                                    snrs=args.snr, recipe=recipe)
        title = f"SNR sweep on {args.source} (one sample per gesture)"
    else:
        report = evaluate.evaluate_sample(args.path, recipe=recipe)
        title = f"sample vocabulary {args.path}"
    lines = [title, f"  accuracy           {report['accuracy']:.3f}  (best label; recipe {recipe})"]
    if "accepted_accuracy" in report:
        lines.append(f"  accepted and right {report['accepted_accuracy']:.3f}  (with rejection)")
    lines.append(f"  dtw_accuracy       {report['dtw_accuracy']:.3f}"
                 + (f"  ({report['dtw_strongest']})" if "dtw_strongest" in report else ""))
    rejection = report.get("rejection")
    if isinstance(rejection, dict) and "left_out_rejected" in rejection:
        lines.append(f"  gesture left out of training: {rejection['left_out_rejected']:.3f} of its "
                     f"performances rejected, {rejection['known_rejected']:.3f} of known ones")
    for row in report.get("sweep", []):
        lines.append(f"  {row['noise']:<8s} SNR {row['snr']:5.1f}: {row['accuracy']:.3f}")
    for row in report.get("magnitude", []):
        lines.append(f"  magnitude x{row['scale']:.2f}: {row['accuracy']:.3f}")
    for user, row in report.get("per_user", {}).items():
        lines.append(f"  user {user}: {row['accuracy']:.3f} (DTW {row['dtw_accuracy']:.3f})")
    for person, row in report.get("per_person", {}).items():
        lines.append(f"  {person}: {row['accuracy']:.3f} (DTW {row['dtw_accuracy']:.3f})")
    for session, row in report.get("per_session", {}).items():
        lines.append(f"  session {session}: {row['accuracy']:.3f} (DTW {row['dtw_accuracy']:.3f})")
    _print(report, args.json, lines)
    return 0


def _bench(args) -> int:
    from workbench.recognition.benchmark import CASES, run_benchmark

    cases = tuple(CASES) if args.case == "all" else (args.case,)
    report = run_benchmark(n_iter=args.iterations, runs=args.runs, cases=cases,
                           threads=args.threads or None)
    lines = [f"Baum-Welch, {report['iterations']} iterations, median of {report['runs']} "
             f"interleaved runs, BLAS threads {report['blas_threads']}:"]
    for name, case in report["cases"].items():
        lines.append(f"  {name} ({case['shape']}): ours {case['ours_s']:.3f} s, "
                     f"hmmlearn log {case['hmmlearn_log_s']:.3f} s ({case['ratio_log']:.1f}x), "
                     f"scaling {case['hmmlearn_scaling_s']:.3f} s ({case['ratio_scaling']:.1f}x)")
    lines += [f"full vocabulary training ({report['vocabulary']}): "
              f"{report['train_vocabulary_s']:.3f} s ({report['train_vocabulary_cpu_s']:.3f} s "
              f"processor time; target 0.5 s), hmmlearn {report['train_vocabulary_hmmlearn_s']:.3f} s "
              f"({report['train_vocabulary_ratio']:.1f}x, processor time "
              f"{report['train_vocabulary_cpu_ratio']:.1f}x)",
              f"recognise one gesture: {1000 * report['recognize_one_s']:.2f} ms "
              f"({1000 * report['recognize_one_cpu_s']:.2f} ms processor time; target 2 ms), "
              f"hmmlearn {1000 * report['recognize_one_hmmlearn_s']:.2f} ms "
              f"({report['recognize_one_ratio']:.1f}x, processor time "
              f"{report['recognize_one_cpu_ratio']:.1f}x)"]
    _print(report, args.json, lines)
    return 0
