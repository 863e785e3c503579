"""The physics of the model, free of any engine: fibres and the array (section 2), tip contact
laws (section 4), counter-surfaces and load paths (section 3), the contact modes (section 5), and
the compiled scalar kernels through which a part opts in to the compiled engine."""
