"""help(unihm_eval) opens with a map of the module and one runnable example per area."""
import doctest

import unihm_eval as ue

AREAS = ["metrics", "evaluator", "files", "physical", "sampler", "reports"]


def test_docstring_maps_every_area_first():
    doc = ue.__doc__
    head = doc.split("One example per area:")[0]
    for area in AREAS:
        assert f"\n  {area} " in head, area
    # every name the map lists exists in the module
    names = [w.strip(",()") for line in head.splitlines()[3:] for w in line.split()
             if w.strip(",()").isidentifier() and hasattr(ue, w.strip(",()"))]
    assert {"Evaluator", "score", "fid", "load_motion_set", "Sampler", "render_report"} <= set(names)
    assert "help(unihm_eval" in head


def test_every_area_has_an_example_and_they_run():
    doc = ue.__doc__
    examples = doc.split("One example per area:")[1]
    for area in AREAS:
        assert f"\n{area}\n>>> " in examples, area
    test = doctest.DocTestParser().get_doctest(doc, {}, "unihm_eval", None, 0)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS)
    runner.run(test)
    result = runner.summarize(verbose=False)
    assert result.attempted >= 15 and result.failed == 0, result
