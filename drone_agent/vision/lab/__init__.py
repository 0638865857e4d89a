"""The vision lab: what makes and measures the flight vision, and never runs on a vehicle.

=====================  ==============================================================
``dataset``            rendered, labelled frames (``SceneSampler``) from the simulator's camera
``train``              the SSD: ``train_data`` (frames), ``train_model`` (loss, ONNX start)
``train_verifier``     the verifier, on the SSD's proposals; ``training_options`` both share
``ssd_net``            the SSD's PyTorch network (the vehicle runs its ONNX export)
``quantize``           the verifier's int8 copy
``evaluate``           AP and centre scores per height band (``scoring``), rendered or real
``operating_point``    the SSD's threshold and what a confirmation adds, after a retrain
``landing_bench``      closed-loop landings in lock step (``landing_run``, ``landing_figures``)
``autopilot_bench``    the agent's own landings on a running autopilot over MAVLink
``progress``           the progress bar the lab's and the benchmarks' long runs draw
``realset/``           real photographs, their labels and provenance
=====================  ==============================================================

The lab imports the simulator and the flight vision; the flight vision imports nothing of it.
"""
