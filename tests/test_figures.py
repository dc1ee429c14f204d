"""Figures draw what the Datasets hold."""

import numpy as np
from matplotlib.figure import Figure

import stochgear as sg
from stochgear import plotting as figures


def test_figure_set():
    p = sg.GearParams()
    bif = sg.bifurcation(p, [0.2, 0.4], transient=30, record=20)
    fig = figures.plot_bifurcation(bif)
    assert isinstance(fig, Figure)
    x, y = fig.axes[0].lines[0].get_data()
    assert x.size == np.isfinite(bif.poincare.values).sum() and set(np.round(x, 6)) == {0.2, 0.4}
    fig = figures.plot_poincare(bif, 0.4)
    assert fig.axes[0].lines[0].get_xdata().size == 20
    sim = sg.simulate(p, 0.2, periods=30, transient=20)
    overview = figures.plot_overview(sim, 0.2)
    assert len(overview.axes) == 4
    th = figures.plot_time_history(sim, 0.2, periods=10)
    assert th.axes[0].lines[0].get_xdata().size == 10 * 256 + 1
    pp = figures.plot_phase_portrait(sim, 0.2)
    np.testing.assert_array_equal(pp.axes[0].lines[0].get_xdata(), sim.x.sel(state="x9").values[0, 0])


def test_lle_beneath_the_diagram():
    p = sg.GearParams()
    bif = sg.bifurcation(p, [0.2, 0.7], transient=30, record=20, lyapunov=True, run=sg.Run(noise=None))
    fig = figures.plot_bifurcation_lle(bif, title="t")
    assert len(fig.axes) == 2
    lle_line = fig.axes[1].lines[0]
    np.testing.assert_array_equal(lle_line.get_ydata(), bif.lle_mean.values)
    assert "Lyapunov" in fig.axes[1].get_ylabel()
    plain = sg.bifurcation(p, [0.2], transient=3, record=3)
    try:
        figures.plot_lle(plain)
    except ValueError as err:
        assert "lyapunov=True" in str(err)
    else:
        raise AssertionError("plot_lle accepted a Dataset without lle")


def test_indicator_figures_draw_the_dataset_values():
    from stochgear.analysis.indicators import stationary_statistics
    from stochgear.analysis.readouts import psd

    p = sg.GearParams()
    stats = stationary_statistics(
        p,
        [0.2, 0.7],
        lyapunov=True,
        run=sg.Run(noise=sg.noise.ConstantSample(0.02, target="eps"), realisations=2),
        averaging=sg.Averaging(transient=30, periods=20),
    )
    fig = figures.plot_density(stats)
    np.testing.assert_array_equal(fig.axes[0].lines[0].get_ydata(), stats.kde.values[0])
    assert "mode" in fig.axes[0].get_legend().get_texts()[0].get_text()
    fig = figures.plot_joint_density(stats, 0.7)
    assert len(fig.axes) == 2  # map and colour bar
    fig = figures.plot_pd_bifurcation(stats)
    np.testing.assert_array_equal(fig.axes[0].lines[0].get_ydata(), stats.modes.values)
    np.testing.assert_array_equal(fig.axes[1].lines[0].get_ydata(), stats.lle_mean.values)
    sim = sg.simulate(p, 0.2, periods=20, transient=10, stride=4)
    spec = psd(sim)
    fig = figures.plot_psd(spec, harmonics=4)
    assert len(fig.axes[0].lines) == 1 + 4
