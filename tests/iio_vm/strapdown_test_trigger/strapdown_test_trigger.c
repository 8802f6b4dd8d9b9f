// SPDX-License-Identifier: GPL-2.0
/*
 * An IIO trigger for the guest test of the node's triggered-buffer path (tests/iio_vm/): named
 * "strapdown-test-trig", fired from an hrtimer at rate_Hz (a module parameter, default 100) while
 * a device uses it. The guest kernel has no software triggers (no iio-trig-hrtimer or
 * iio-trig-sysfs) and i2c-stub has no interrupt line, so a driver's own data-ready trigger never
 * fires there. `fired` (read-only) counts the polls, so the test can compare scans with them.
 * Built at test time against the guest kernel's headers (tests/iio_vm/run.sh).
 */
#include <linux/hrtimer.h>
#include <linux/iio/iio.h>
#include <linux/iio/trigger.h>
#include <linux/ktime.h>
#include <linux/module.h>

static unsigned int rate_Hz = 100;
module_param(rate_Hz, uint, 0444);
MODULE_PARM_DESC(rate_Hz, "how often the trigger fires while in use, Hz (1-10000)");
static unsigned long fired;
module_param(fired, ulong, 0444);
MODULE_PARM_DESC(fired, "polls since the module was loaded");

static struct iio_trigger *test_trigger;
static struct hrtimer test_timer;
static ktime_t test_period;

/* Hard-interrupt context (an hrtimer's default), which iio_trigger_poll() expects: it runs each
 * consumer's top half here and wakes its threaded handler (the driver's bus read). */
static enum hrtimer_restart test_trigger_tick(struct hrtimer *timer)
{
	fired++;
	iio_trigger_poll(test_trigger);
	hrtimer_forward_now(timer, test_period);
	return HRTIMER_RESTART;
}

/* The timer runs only while a buffer is enabled on a device that uses this trigger. */
static int test_trigger_set_state(struct iio_trigger *trig, bool on)
{
	if (on)
		hrtimer_start(&test_timer, test_period, HRTIMER_MODE_REL);
	else
		hrtimer_cancel(&test_timer);
	return 0;
}

static const struct iio_trigger_ops test_trigger_ops = {
	.set_trigger_state = test_trigger_set_state,
};

static int __init test_trigger_init(void)
{
	int ret;

	if (rate_Hz < 1 || rate_Hz > 10000)
		return -EINVAL;
	test_period = ns_to_ktime(NSEC_PER_SEC / rate_Hz);
	hrtimer_init(&test_timer, CLOCK_MONOTONIC, HRTIMER_MODE_REL);
	test_timer.function = test_trigger_tick;
	test_trigger = iio_trigger_alloc(NULL, "strapdown-test-trig");
	if (!test_trigger)
		return -ENOMEM;
	test_trigger->ops = &test_trigger_ops;
	ret = iio_trigger_register(test_trigger);
	if (ret) {
		iio_trigger_free(test_trigger);
		return ret;
	}
	return 0;
}

static void __exit test_trigger_exit(void)
{
	iio_trigger_unregister(test_trigger);
	hrtimer_cancel(&test_timer);
	iio_trigger_free(test_trigger);
}

module_init(test_trigger_init);
module_exit(test_trigger_exit);
MODULE_DESCRIPTION("strapdown's test IIO trigger: an hrtimer at rate_Hz");
MODULE_LICENSE("GPL");
