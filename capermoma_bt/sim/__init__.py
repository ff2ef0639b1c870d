"""capermoma_bt.sim"""
